"""Take the network away from this process for good: a seccomp filter lets `socket()` make only
AF_UNIX sockets (and refuses io_uring, which could make them too), so no query, however spelt, can
reach another host or a port on this one. Linux x86-64 and arm64; anywhere else it refuses to start.
"""

from __future__ import annotations

import ctypes
import errno
import platform
import socket
import struct

_PR_SET_NO_NEW_PRIVS = 38
_PR_SET_SECCOMP = 22
_SECCOMP_MODE_FILTER = 2
_RET_ALLOW = 0x7FFF0000
_RET_ERRNO = 0x00050000 | errno.EPERM
_LD_ABS, _JEQ, _JGE, _RET = 0x20, 0x15, 0x35, 0x06
_IO_URING_SETUP = 425
# machine -> (AUDIT_ARCH_*, __NR_socket, first number of a second ABI on the same arch, or "never")
_ARCHES = {"x86_64": (0xC000003E, 41, 0x40000000), "aarch64": (0xC00000B7, 198, 0xFFFFFFFF)}


class _Filter(ctypes.Structure):
    _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.c_char_p)]


def _program(arch: int, nr_socket: int, second_abi: int) -> bytes:
    insns = [
        (_LD_ABS, 0, 0, 4),                 # 0 arch
        (_JEQ, 1, 0, arch),                 # 1 our ABI: go on
        (_RET, 0, 0, _RET_ERRNO),           # 2 another ABI: refuse every call
        (_LD_ABS, 0, 0, 0),                 # 3 syscall number
        (_JGE, 4, 0, second_abi),           # 4 x32 numbers: refuse
        (_JEQ, 3, 0, _IO_URING_SETUP),      # 5 io_uring: refuse
        (_JEQ, 0, 3, nr_socket),            # 6 not socket(): allow
        (_LD_ABS, 0, 0, 16),                # 7 socket()'s family (low word of args[0])
        (_JEQ, 1, 0, socket.AF_UNIX),       # 8 AF_UNIX: allow
        (_RET, 0, 0, _RET_ERRNO),           # 9 refuse
        (_RET, 0, 0, _RET_ALLOW),           # 10 allow
    ]
    return b"".join(struct.pack("=HBBI", *i) for i in insns)


def forbid_network() -> None:
    """Install the filter on this process and every thread and child it makes later; OSError if it cannot."""
    machine = platform.machine()
    if machine not in _ARCHES:
        raise OSError(f"cannot take the network away on {machine}: no seccomp filter for it")
    code = _program(*_ARCHES[machine])
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_NO_NEW_PRIVS) failed")
    prog = _Filter(len(code) // 8, code)
    if libc.prctl(_PR_SET_SECCOMP, _SECCOMP_MODE_FILTER, ctypes.byref(prog), 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_SECCOMP) failed")
