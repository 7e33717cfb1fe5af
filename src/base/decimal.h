/*
 * base/decimal.h: the strict number syntax of what a person types, on the
 * command line and in curve files.
 *
 * A decimal number is  [-+] digits [. digits] [(e|E) [-+] digits]  (or
 * with the digits only after the point, ".5"), nothing before or after:
 * no spaces, no hexadecimal floats ("0x1p-3"), no "inf" or "nan"
 * spellings, which C's strtod accepts too.  An integer is  [-+] digits.
 * The value is strtod's / strtol's of that text.
 */
#ifndef MORPHO_BASE_DECIMAL_H
#define MORPHO_BASE_DECIMAL_H

/** 1 if s is exactly a decimal number (above). */
int mo_is_decimal(const char *s);

/** s as a decimal number: 0, or -1 if it is not one or its value overflows
 *  a double (an underflow to a subnormal or zero is accepted). */
int mo_parse_decimal(const char *s, double *out);

/** s as an integer: 0, or -1 if it is not one or overflows a long. */
int mo_parse_integer(const char *s, long *out);

#endif
