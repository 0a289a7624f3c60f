/*
 * The controller's host programs on Linux (vp-fw, vp-loop): what needs the operating system and
 * must stay out of fwhost (which the MCU image builds too): the boot token from the kernel's
 * random source, and the --seed option that replaces it in lockstep tests.
 */
#ifndef VP_FWHOST_OS_H
#define VP_FWHOST_OS_H

#include <stddef.h>
#include <stdint.h>

/* a boot token (never 0) from the kernel's random source (getrandom): 0 ok, -1 with message */
int fwhost_random_token(uint32_t *token, char *err, size_t errlen);
/* --seed N: a decimal 64-bit number; 0 ok, -1 with message */
int fwhost_parse_seed(const char *arg, uint64_t *seed, char *err, size_t errlen);

#endif
