name: ui_live_sine
description: a short real-time run for the browser page tests (a sine through a gain)
stop: 30.0
base_step: 0.01
real_time: true
components:
  ref:  {type: wave_sine, parameters: {amplitude: 2.0, period: 2.0}}
  gain: {type: gain, parameters: {k: 3.0}}
connections:
  - ref.z -> gain.u
plot:
  title: sine
  panels:
    - {title: Reference, ylabel: m, signals: [ref.z]}
    - {title: Gain, ylabel: m, signals: [gain.y]}
    - {title: Error, ylabel: m, error: [gain.y, ref.z]}
