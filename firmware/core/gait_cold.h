/*
 * gait_cold.h - optimisation markers for the gait engine's files (gait*.c,
 * quintic.c), chosen function by function by the size of the
 * firmware ELF (bench/20_gait.sh for the frame's cycles). Code between
 * GAIT_COLD_BEGIN and GAIT_COLD_END is built with -Os: what runs once per
 * start, change or swing, and per-frame code that came out smaller and fast
 * enough; GAIT_O2_BEGIN/END mark the few functions of -Os files that are
 * smaller under -O2. Elsewhere the files keep their own level.
 */
#ifndef GAIT_COLD_H
#define GAIT_COLD_H

#if defined(__AVR__)
#define GAIT_COLD_BEGIN _Pragma("GCC push_options") _Pragma("GCC optimize(\"Os\")")
#define GAIT_COLD_END _Pragma("GCC pop_options")
#define GAIT_O2_BEGIN _Pragma("GCC push_options") _Pragma("GCC optimize(\"O2\")")
#define GAIT_O2_END _Pragma("GCC pop_options")
#else
#define GAIT_COLD_BEGIN
#define GAIT_COLD_END
#define GAIT_O2_BEGIN
#define GAIT_O2_END
#endif

#endif
