/* kin_float.h - the leg IK in avr-libc float: the baseline for ik_leg. */
#ifndef KIN_FLOAT_H
#define KIN_FLOAT_H

/* Foot in the leg frame (mm) -> joint angles (rad). 0 on success, 1 out of
 * reach, 2 outside joint limits (out untouched on error). */
int kin_float_ik(float x_mm, float y_mm, float z_mm, float out_rad[3]);

#endif /* KIN_FLOAT_H */
