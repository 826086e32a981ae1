"""The ``udp`` driver: a device (PLC, cRIO, LabVIEW loop) speaking fixed datagrams.

The datagrams are the bus codec messages of the device protocol
(docs/device_protocol.md): the bridge sends a COMMAND (44-byte header +
float64 inputs) to ``peer`` on every write; the device sends SAMPLEs (header +
float64 outputs) to ``listen``. The driver has no INFO from the device: the
variables are declared in the options::

    listen: 127.0.0.1:9001      # the bridge's UDP socket
    peer: 127.0.0.1:9002        # the device's
    inputs:  [{name: u, unit: V, min: -10, max: 10}]
    outputs: [{name: f_meas, unit: N}]

A datagram that is not a SAMPLE with the declared number of outputs (and
``schema`` 0 or the outputs' hash), or that comes from another address, is
counted in ``garbage`` and refused; it never stops the bridge.
"""

from __future__ import annotations

import socket

from pydantic import Field

from ..bus.codec import SAMPLE, CodecError
from ..errors import UserError
from .config import _Spec, validate_options
from .driver import Driver
from .protocol import SAFE, Signal, check_message, encode_command, values_schema


class SignalSpec(_Spec):
    name: str = Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")
    unit: str = ""
    min: float | None = Field(None, allow_inf_nan=False)
    max: float | None = Field(None, allow_inf_nan=False)
    description: str = ""


class UdpOptions(_Spec):
    listen: str
    peer: str
    inputs: list[SignalSpec]
    outputs: list[SignalSpec]


def parse_address(text: str, where: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 <= int(port) < 65536:
        raise UserError(f"expected HOST:PORT, got {text!r}", where)
    return host, int(port)


class UdpDriver(Driver):
    def __init__(self, options, config, source):
        super().__init__(options, config, source)
        self.opt = validate_options(UdpOptions, config, source)
        self.listen = parse_address(self.opt.listen, source.where("options", "listen"))
        self.peer = parse_address(self.opt.peer, source.where("options", "peer"))
        self.garbage = self.received = self.sent = 0
        self.last_error: str | None = None
        self._seq = 0

    def open(self):
        ins = [Signal(s.name, s.unit, s.min, s.max, s.description) for s in self.opt.inputs]
        outs = [Signal(s.name, s.unit, s.min, s.max, s.description) for s in self.opt.outputs]
        self.n_out = len(outs)
        self.in_schema = values_schema(s.name for s in ins)
        self.out_schema = values_schema(s.name for s in outs)
        sock = self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind(self.listen)
        except OSError as e:
            sock.close()
            raise UserError(f"cannot bind UDP {self.opt.listen}: {e.strerror}",
                            self.source.where("options", "listen")) from None
        sock.setblocking(False)
        self.peer_ip = socket.gethostbyname(self.peer[0])
        return ins, outs

    def read(self, now_ns):
        latest = None
        while True:
            try:
                data, addr = self.sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError as e:     # e.g. ICMP port unreachable from an earlier send
                self.last_error = str(e)
                break
            if addr[0] != self.peer_ip:
                self.garbage += 1
                self.last_error = f"datagram from {addr[0]}:{addr[1]}, not the device"
                continue
            try:
                msg = check_message(data, SAMPLE, self.n_out, self.out_schema)
            except CodecError as e:
                self.garbage += 1
                self.last_error = str(e)
                continue
            self.received += 1
            latest = msg.values
        return latest

    def _send(self, values, now_ns, flags):
        self._seq += 1
        try:
            self.sock.sendto(encode_command(self._seq, values, now_ns, 0, self.in_schema, flags),
                             self.peer)
            self.sent += 1
        except OSError as e:
            self.last_error = str(e)

    def write(self, values, now_ns):
        self._send(values, now_ns, 0)

    def safe(self, values, now_ns):
        self._send(values, now_ns, SAFE)

    def close(self):
        self.sock.close()

    def stats(self):
        return {"udp_received": self.received, "udp_garbage": self.garbage,
                "udp_sent": self.sent, "udp_last_error": self.last_error}
