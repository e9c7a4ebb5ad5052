/*
 * flashstr.h - constant strings that stay in flash on the AVR.
 *
 * On the ATmega644P every ordinary string literal is copied into the 4 KB of
 * SRAM at start-up; the reply texts and help would not fit. avr-gcc's named
 * address space __flash keeps them in program memory and reads them with LPM.
 * Elsewhere FLASH is empty and FSTR is the literal itself.
 */
#ifndef FLASHSTR_H
#define FLASHSTR_H

#if defined(__AVR__)
#define FLASH __flash
#define FSTR(s) (__extension__({ static const __flash char fstr_[] = (s); &fstr_[0]; }))
#else
#define FLASH
#define FSTR(s) (s)
#endif

#endif
