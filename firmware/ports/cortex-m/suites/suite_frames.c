/* suite_frames.c - see suite_frames.h. */
#include "suite_frames.h"

#include <string.h>

#include "frac_e2e.h"

static void put_le16(uint8_t *p, int16_t v)
{
    const uint16_t u = (uint16_t)v;
    p[0] = (uint8_t)(u & 0xFFu);
    p[1] = (uint8_t)(u >> 8);
}

void frac_suite_sensor_frame(frac_can_frame *f, uint16_t id, const int16_t *raw3, uint8_t counter)
{
    memset(f, 0, sizeof *f);
    f->id = id;
    f->flags = (uint8_t)(FRAC_CAN_FLAG_FD | FRAC_CAN_FLAG_BRS);
    f->len = 8u;
    f->data[1] = (uint8_t)(counter & 0x0Fu);
    put_le16(&f->data[2], raw3[0]);
    put_le16(&f->data[4], raw3[1]);
    put_le16(&f->data[6], raw3[2]);
    (void)frac_e2e_seal(id, f->data, 8u);
}

int32_t frac_suite_le_signal(const uint8_t *d, uint32_t start, uint32_t len)
{
    uint64_t word = 0u;
    uint32_t i;
    uint64_t v;
    for (i = 0u; i < 8u; ++i) {
        word |= (uint64_t)d[i] << (8u * i);
    }
    v = (word >> start) & ((1u << len) - 1u);
    if ((v >> (len - 1u)) != 0u) {
        return (int32_t)((int64_t)v - ((int64_t)1 << len));
    }
    return (int32_t)v;
}
