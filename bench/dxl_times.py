"""Bus time of the driver's transactions on the PC model (bench/30_dxl.sh).

Runs the portable driver (libhexcore.so: core + PC HAL + virtual servos)
against 18 virtual AX-12 on the virtual clock, which charges 10 us a byte at
1 Mbps, ~20 us servo processing and the servo's return delay, so the times
are those of the real wire, not of this PC. Prints `bench dxl_<what> us=N`.
"""

from __future__ import annotations

import ctypes
import sys

from hexapod import paths


def main() -> int:
    lib = ctypes.CDLL(str(paths.core_library()))
    lib.hal_native_now_ns.restype = ctypes.c_uint64
    lib.vbus_create.restype = ctypes.c_void_p
    lib.vbus_create.argtypes = [ctypes.c_void_p, ctypes.c_uint8, ctypes.c_uint32]
    lib.hal_native_bus_attach.argtypes = [ctypes.c_void_p]
    lib.vbus_destroy.argtypes = [ctypes.c_void_p]
    count = ctypes.c_uint8.in_dll(lib, "dxl_robot_id_count").value
    ids = (ctypes.c_uint8 * count).in_dll(lib, "dxl_robot_ids")

    # Opaque buffers, larger than the C structs (dxl_t is about 200 bytes).
    d = ctypes.create_string_buffer(1024)
    rep = ctypes.create_string_buffer(256)
    health = ctypes.create_string_buffer(64)
    found = ctypes.create_string_buffer(256)

    lib.hal_native_reset()
    bus = lib.vbus_create(ids, count, 1000000)
    lib.hal_native_bus_attach(bus)
    lib.dxl_init(d)

    def timed(fn, *args):
        t0 = lib.hal_native_now_ns()
        r = fn(*args)
        return r, (lib.hal_native_now_ns() - t0) // 1000

    r, us = timed(lib.dxl_startup, d, ids, count, rep)
    if r != 0:
        print(f"dxl_times: start-up failed: {r}", file=sys.stderr)
        return 1
    print(f"bench dxl_startup18 us={us} servos={count}")
    r, us = timed(lib.dxl_ping, d, ids[0])
    print(f"bench dxl_ping us={us}")
    r, us = timed(lib.dxl_health, d, ids[0], health)
    print(f"bench dxl_health_read us={us}")
    n, us = timed(lib.dxl_scan, d, 0, 253, found, 255)
    print(f"bench dxl_scan254 us={us} found={n}")
    # a missing servo: one attempt plus the default retry
    r, us = timed(lib.dxl_ping, d, 200)
    print(f"bench dxl_ping_missing us={us} result={r}")
    lib.hal_native_reset()
    lib.vbus_destroy(bus)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
