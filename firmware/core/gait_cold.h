/*
 * gait_cold.h - size-over-speed markers for the gait engine's files (gait*.c,
 * quintic.c). Those files are -O2 on the AVR for the control frame's
 * constant shifts; code between GAIT_COLD_BEGIN and GAIT_COLD_END runs once
 * per start, change or swing, not per frame, and is built with -Os to save
 * flash.
 */
#ifndef GAIT_COLD_H
#define GAIT_COLD_H

#if defined(__AVR__)
#define GAIT_COLD_BEGIN _Pragma("GCC push_options") _Pragma("GCC optimize(\"Os\")")
#define GAIT_COLD_END _Pragma("GCC pop_options")
#else
#define GAIT_COLD_BEGIN
#define GAIT_COLD_END
#endif

#endif
