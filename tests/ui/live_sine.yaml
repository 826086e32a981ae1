name: ui_live_sine
description: >
  the browser page tests' run (a sine through a gain; the live test adds --real-time)
stop: 30.0
base_step: 0.01
components:
  ref:  {type: wave_sine, parameters: {amplitude: 2.0, period: 2.0, bias: 0.0}}
  gain: {type: gain, parameters: {k: 1.5}}
connections:
  - ref.z -> gain.u
plot:
  title: sine
  panels:
    - {title: Reference, ylabel: m, signals: [ref.z]}
    - {title: Gain, ylabel: m, signals: [gain.y]}
    - {title: Error, ylabel: m, error: [gain.y, ref.z]}
