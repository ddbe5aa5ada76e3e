/**
 * @file frac_law_ops.h
 * @brief PRIVATE to frac_law.c and frac_fam.c: the law's hot-path arithmetic.
 *
 * The step calls these ~30 times per corner with constant shift counts. At -Os
 * the general helpers of frac_fixed.h (any shift count, any int64) are not
 * inlined and cost 20-35 instructions a call on Cortex-M; these have the same
 * rounding (half up) and saturation (FRAC_STATUS_SATURATED), assume the
 * operand bounds stated per helper (every call site meets them, see the
 * comments in frac_law.c), and are forced inline.
 */
#ifndef FRAC_LAW_OPS_H
#define FRAC_LAW_OPS_H

#include <stdint.h>

#include "frac_fixed.h"
#include "frac_status.h"

#if defined(__GNUC__)
#define LAW_INLINE static inline __attribute__((always_inline))
#else
#define LAW_INLINE static inline
#endif

/*
 * law_rnd64 — x / 2^s rounded half up: floor((x + 2^(s-1)) / 2^s).
 * Precondition (every call site): 1 <= s <= 62 and |x| <= 2^62 + 2^59, so the
 * addition cannot overflow; then floor((x + 2^(s-1)) / 2^s) = floor(x / 2^s + 1/2)
 * is exactly frac_shr_rnd_i64's result. (frac_asr64 compiles to one shift.)
 */
LAW_INLINE int64_t law_rnd64(int64_t x, uint32_t s)
{
    return frac_asr64(x + ((int64_t)1 << (s - 1u)), s);
}

/*
 * law_sat32 — int64 -> int32, clamped to the bounds with FRAC_STATUS_SATURATED
 * (as frac_sat32). In range <=> x + 2^31 in [0, 2^32): one unsigned test on
 * the hot path, the sign is looked at only when saturating.
 */
LAW_INLINE int32_t law_sat32(int64_t x, frac_status_t *st)
{
    if ((((uint64_t)x + UINT64_C(0x80000000)) >> 32) != 0u) {
        *st |= FRAC_STATUS_SATURATED;
        return (x < 0) ? INT32_MIN : INT32_MAX;
    }
    return (int32_t)x;
}

/* law_rnd_sat32 — law_rnd64 then law_sat32 (as frac_shr_rnd_sat32 for the bounded operands). */
LAW_INLINE int32_t law_rnd_sat32(int64_t x, uint32_t s, frac_status_t *st)
{
    return law_sat32(law_rnd64(x, s), st);
}

/* law_add_sat / law_sub_sat — as frac_add_sat / frac_sub_sat. */
LAW_INLINE int32_t law_add_sat(int32_t a, int32_t b, frac_status_t *st)
{
    return law_sat32((int64_t)a + (int64_t)b, st);
}

LAW_INLINE int32_t law_sub_sat(int32_t a, int32_t b, frac_status_t *st)
{
    return law_sat32((int64_t)a - (int64_t)b, st);
}

/*
 * law_mul — exact 32 x 32 -> 64 product (frac_mul_wide), |result| <= 2^62.
 * ARMv6-M (Cortex-M0/M0+) has no long multiply: there the compiler calls the
 * 64 x 64 routine __aeabi_lmul. FRAC_LAW_MUL16 (defined automatically for
 * ARMv6-M) builds the product from four 16 x 16 -> 32 MULS instead:
 * a = ah 2^16 + al (ah signed, al in [0, 2^16)), likewise b, and
 * a b = ah bh 2^32 + (ah bl + al bh) 2^16 + al bl, each partial product exact
 * in 32 bits (|ah bl| < 2^31, al bl < 2^32). tests/c/CMakeLists.txt builds
 * test_law a second time with FRAC_LAW_MUL16 so the host runs this path too.
 */
#if defined(__ARM_ARCH_6M__) && !defined(FRAC_LAW_MUL16)
#define FRAC_LAW_MUL16 1
#endif

#if defined(FRAC_LAW_MUL16)
LAW_INLINE int64_t law_mul(int32_t a, int32_t b)
{
    const int32_t ah = frac_asr32(a, 16u);
    const int32_t bh = frac_asr32(b, 16u);
    const uint32_t al = (uint32_t)a & 0xFFFFu;
    const uint32_t bl = (uint32_t)b & 0xFFFFu;
    const int64_t cross = (int64_t)(ah * (int32_t)bl) + (int64_t)((int32_t)al * bh);
    return ((int64_t)(ah * bh) * ((int64_t)1 << 32)) + (cross * 65536) + (int64_t)(al * bl);
}
#else
LAW_INLINE int64_t law_mul(int32_t a, int32_t b)
{
    return (int64_t)a * (int64_t)b;
}
#endif

/* law_shr_rnd32 — x / 2^s rounded half up for int32 x, 1 <= s <= 31 (as frac_shr_rnd). */
LAW_INLINE int32_t law_shr_rnd32(int32_t x, uint32_t s)
{
    return frac_asr32(x, s) + (frac_asr32(x, s - 1u) & 1);
}

/*
 * law_umul — exact 32 x 32 -> 64 unsigned product; the same four 16 x 16
 * products under FRAC_LAW_MUL16: al bl + (ah bl + al bh) 2^16 + ah bh 2^32,
 * the middle sum formed in 64 bits (it can reach 2^33).
 */
#if defined(FRAC_LAW_MUL16)
LAW_INLINE uint64_t law_umul(uint32_t a, uint32_t b)
{
    const uint32_t ah = a >> 16;
    const uint32_t bh = b >> 16;
    const uint32_t al = a & 0xFFFFu;
    const uint32_t bl = b & 0xFFFFu;
    const uint64_t cross = (uint64_t)(ah * bl) + (uint64_t)(al * bh);
    return ((uint64_t)(ah * bh) << 32) + (cross << 16) + (uint64_t)(al * bl);
}
#else
LAW_INLINE uint64_t law_umul(uint32_t a, uint32_t b)
{
    return (uint64_t)a * (uint64_t)b;
}
#endif

#endif /* FRAC_LAW_OPS_H */
