/*
 * Fixture for the no-float token scan (ctest nofloat_scan_ignores_comments):
 * every float, double, 1.5, 2e3 and <math.h> in this file sits in a comment,
 * a string or a character literal, or is part of an identifier or an integer
 * constant, so the scan must report 0 lines. Never compiled into anything.
 */
#include <stdint.h>

/* a block comment with double and 0.5f, containing // and ' and " */
// a line comment with float and 1e-3 and /* an opener
#define FRAC_FIXTURE_NAME "float double 1.5 /* not a comment */" /* trailing: float */
static const char k_quote = '"';   /* float */
static const char k_apos = '\'';   // double
static const char *const k_escaped = "a \" double \\"; /* "float" */
static const uint32_t k_hex = 0x1e3u + 0xFFu + 0xE5u; /* hex digits, not exponents */
static const uint32_t k_suffixed = 10u + 20UL + 3U;

struct frac_fixture_s {
    int32_t floating_mode;
    int32_t doubled;
    int32_t x_float;
    int32_t e1;
    int32_t x1;
};

int32_t frac_fixture_fn(const struct frac_fixture_s *s, int32_t a, int32_t b);

int32_t frac_fixture_fn(const struct frac_fixture_s *s, int32_t a, int32_t b)
{
    /* multi-line comment with float
       and double
       and 3.25 */
    return (a / b) + s->x1 + s->e1 + s->doubled + s->floating_mode + s->x_float + (int32_t)k_hex +
           (int32_t)k_suffixed + (int32_t)k_quote + (int32_t)k_apos + (int32_t)sizeof FRAC_FIXTURE_NAME +
           (int32_t)(k_escaped[0]);
}
