/* one hexadecimal digit's value (candump logs, slcan): 0..15, or -1 for any other character */
#ifndef VP_HEX_H
#define VP_HEX_H

static inline int vp_hex_digit(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    return -1;
}

#endif
