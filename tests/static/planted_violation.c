/* A planted MISRA violation: tests/python/test_static_analysis.py checks that the static stage
 * (tests/static/run_cppcheck.py) reports it as NEW and fails. Never part of a build. */
#include <stdint.h>

int32_t frac_planted(int32_t x)
{
    int32_t y = x;
    if (y < 0) {
        goto done; /* rule 15.1: goto */
    }
    y = y + 010; /* rule 7.1: octal constant */
done:
    return y;
}
