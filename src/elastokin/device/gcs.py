"""The GCS 2.0 line protocol as pure code: bytes in, bytes out, no sockets, no threads.

Written from the public GCS 2.0 conventions (framing, space-LF continuation, error codes) and
checked against what PIPython sends and parses; tested by feeding bytes
(``tests/test_device_gcs.py``).  A :class:`GCSSession` is one client connection:

* **Framing.**  A command is a line ending in LF (a CR before it is ignored); several can
  arrive in one packet and a line can be split over packets.  The single-byte commands
  ``#5`` (0x05), ``#7`` (0x07) and ``#24`` (0x18) arrive without LF and are executed as
  soon as they are seen.  A line longer than :data:`MAX_LINE` bytes is dropped up to its
  LF and latches error 3 (command too long): memory per client stays bounded.
* **Answers.**  A query answers one or more lines; every line but the last ends with
  ``" \\n"`` (space, LF), the last with ``"\\n"``.  Set-commands answer nothing.
* **Errors.**  A failed command answers nothing and latches a GCS error code in the
  session; ``ERR?`` answers the code and clears it (0: none).  The latch is per
  connection, so one client never reads another's error.

The commands themselves live in a *handler* (``handler(name, args) -> list of str or
None``, raising :class:`GCSError`) — :class:`~elastokin.device.gcs_commands.GCSDevice`.
"""

from __future__ import annotations

import logging
import re

__all__ = [
    "GCSError",
    "GCSSession",
    "ERRORS",
    "MAX_LINE",
    "CONTROL_COMMANDS",
    "E_PARAM_SYNTAX",
    "E_UNKNOWN_COMMAND",
    "E_COMMAND_TOO_LONG",
    "E_POS_OUT_OF_LIMITS",
    "E_VEL_OUT_OF_LIMITS",
    "E_SET_PIVOT_NOT_POSSIBLE",
    "E_STOP",
    "E_INVALID_AXIS",
    "E_PARAM_OUT_OF_RANGE",
    "E_DOUBLE_AXIS",
    "E_PARAM_NR",
    "E_NOT_ALLOWED_IN_MOTION",
    "format_answer",
    "split_line",
]

#: Longest command line accepted, bytes (LF excluded).
MAX_LINE = 4096

E_PARAM_SYNTAX = 1
E_UNKNOWN_COMMAND = 2
E_COMMAND_TOO_LONG = 3
E_POS_OUT_OF_LIMITS = 7
E_VEL_OUT_OF_LIMITS = 8
E_SET_PIVOT_NOT_POSSIBLE = 9
E_STOP = 10
E_INVALID_AXIS = 15
E_PARAM_OUT_OF_RANGE = 17
E_DOUBLE_AXIS = 22
E_PARAM_NR = 24
E_NOT_ALLOWED_IN_MOTION = 93

#: The GCS error codes this server latches, with their meaning here.
ERRORS = {
    E_PARAM_SYNTAX: "parameter syntax error (not a number, an axis without a value, ...)",
    E_UNKNOWN_COMMAND: "unknown command",
    E_COMMAND_TOO_LONG: f"command line longer than {MAX_LINE} bytes (dropped)",
    E_POS_OUT_OF_LIMITS: "position out of limits: the move would leave a slider's stroke, exceed the "
    "flexure stress limit or a slider's speed, or the pose cannot be assembled; "
    "nothing moved",
    E_VEL_OUT_OF_LIMITS: "velocity out of limits",
    E_SET_PIVOT_NOT_POSSIBLE: "the pivot can be set only while U = V = W = 0",
    E_STOP: "controller was stopped by command (STP, HLT, #24)",
    E_INVALID_AXIS: "invalid axis identifier",
    E_PARAM_OUT_OF_RANGE: "parameter out of range",
    E_DOUBLE_AXIS: "an axis is given twice",
    E_PARAM_NR: "wrong number of parameters",
    E_NOT_ALLOWED_IN_MOTION: "command not allowed while the platform moves",
}

#: Single-byte commands (no LF): byte -> name.
CONTROL_COMMANDS = {0x05: "#5", 0x07: "#7", 0x18: "#24"}
_SPLIT = re.compile(rb"([\x05\x07\x18\n])")
_log = logging.getLogger(__name__)


class GCSError(Exception):
    """A command failed with a GCS error code (latched for ``ERR?``)."""

    def __init__(self, code: int, detail: str = ""):
        super().__init__(f"GCS error {code}: {detail or ERRORS.get(code, '')}")
        self.code = code
        self.detail = detail


def format_answer(lines) -> bytes:
    """One answer: lines joined by ``" \\n"``, ended by ``"\\n"`` (cp1252 bytes)."""
    return (" \n".join(lines) + "\n").encode("cp1252", errors="replace")


def split_line(line: str) -> tuple[str, list[str]]:
    """``"MOV X 1 Y 2"`` → ``("MOV", ["X", "1", "Y", "2"])``; the command upper-cased."""
    words = line.split()
    return words[0].upper(), words[1:]


class GCSSession:
    """One client connection of the GCS protocol (sans-I/O).

    Parameters
    ----------
    handler : callable
        ``handler(name, args) -> list of str | None``: executes one command (name
        upper-cased, e.g. ``"MOV"``, ``"POS?"``, ``"#5"``; args the remaining words) and
        returns the answer lines of a query, None for a set-command; raises
        :class:`GCSError` on failure.  Any other exception is a server bug: it is latched
        as error 1 and never propagates to the transport.
    max_line : int
        Longest accepted line, bytes.

    Notes
    -----
    :meth:`receive` is the whole interface: feed it what arrived, send back what it returns.
    """

    def __init__(self, handler, *, max_line: int = MAX_LINE):
        self.handler = handler
        self.max_line = int(max_line)
        self.error = 0
        self._buffer = bytearray()
        self._dropping = False  # inside an overlong line, until its LF

    def receive(self, data: bytes) -> bytes:
        """Feed received bytes; returns the bytes to send back (possibly empty)."""
        out = bytearray()
        for piece in _SPLIT.split(bytes(data)):
            if not piece:
                continue
            if len(piece) == 1 and piece[0] in CONTROL_COMMANDS:
                out += self._execute(CONTROL_COMMANDS[piece[0]], [])
            elif piece == b"\n":
                if self._dropping:
                    self._dropping = False
                else:
                    out += self._line(bytes(self._buffer))
                self._buffer.clear()
            elif not self._dropping:
                self._buffer += piece
                if len(self._buffer) > self.max_line:
                    self._buffer.clear()
                    self._dropping = True
                    self.error = E_COMMAND_TOO_LONG
        return bytes(out)

    # -- internals ----------------------------------------------------------------------------
    def _line(self, raw: bytes) -> bytes:
        text = raw.decode("cp1252", errors="replace").strip()
        if not text:
            return b""
        name, args = split_line(text)
        if name == "ERR?":
            if args:
                self.error = E_PARAM_NR
                return b""
            code, self.error = self.error, 0
            return format_answer([str(code)])
        return self._execute(name, args)

    def _execute(self, name: str, args: list[str]) -> bytes:
        try:
            answer = self.handler(name, args)
        except GCSError as exc:
            self.error = exc.code
            return b""
        except Exception:  # a bug must not take the server down: log, latch and go on
            _log.exception("GCS command %s %s failed", name, " ".join(args))
            self.error = E_PARAM_SYNTAX
            return b""
        if answer is None:
            return b""
        if isinstance(answer, bytes):  # a raw single-byte answer (#7)
            return answer
        return format_answer(answer)
