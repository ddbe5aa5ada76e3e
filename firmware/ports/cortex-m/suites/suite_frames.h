/*
 * suite_frames.h - CAN frames the on-target suites build and read, in one place (app_cycle.c and
 * ecu_xcp_vectors.c): a sealed SensorXX frame from three raw signal values, and a little-endian signed
 * signal of an 8-byte payload (the ActuatorCmd forces). Test code only: the ECU itself uses the generated
 * codec (firmware/generated/frac_can.c).
 */
#ifndef FRAC_SUITE_FRAMES_H
#define FRAC_SUITE_FRAMES_H

#include <stdint.h>

#include "frac_port.h"

/* SensorXX `id`: byte 0 Crc, byte 1 Counter (bits 0-3) | SensorFault (bit 4) = 0, then deflection,
 * deflection rate and velocity (`raw3`) as int16 little-endian; CAN FD with BRS, 8 bytes, sealed (E2E). */
void frac_suite_sensor_frame(frac_can_frame *f, uint16_t id, const int16_t *raw3, uint8_t counter);

/* The signed signal of `len` bits (2..31) at bit `start` of the 8-byte little-endian (Intel) payload `d`. */
int32_t frac_suite_le_signal(const uint8_t *d, uint32_t start, uint32_t len);

#endif /* FRAC_SUITE_FRAMES_H */
