"""Mutations of the ECU application that the safety tests (tests/python/test_ecu_safety.py) must kill.

One entry per safety rule (at least): the rule, what the mutation does, the file, the exact text it replaces
(which must occur exactly once, so a mutant can never silently stop applying when the code changes) and the
replacement, and a pytest ``-k`` expression naming the tests expected to fail. tests/mutation/run_mutants.py
builds ``libfrac_sil.so`` with each mutation and runs those tests against it; a mutant that survives is a rule
without a test that can fail.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Mutant:
    name: str
    rule: str
    what: str
    file: str  # repository-relative
    old: str
    new: str
    tests: str  # pytest -k expression over tests/python/test_ecu_safety.py

APP = "firmware/src/frac_app.c"
OUTPUT = "firmware/src/frac_output.c"

MUTANTS: tuple[Mutant, ...] = (
    Mutant("frame_runs_step", "tick_only", "a received RR frame runs a control step (the old lockstep)", APP,
           "    if (chk->handler(app, chk, frame->data, now_us)) {\n        count(&n->rx_accepted);\n    }",
           "    if (chk->handler(app, chk, frame->data, now_us)) {\n        count(&n->rx_accepted);\n"
           "        if (chk->corner == FRAC_CORNER_RR) {\n            control_step(app, now_us);\n        }\n    }",
           "frames_never_run_a_step"),
    Mutant("timeout_ge", "timeout", "a sample exactly the timeout old counts as timed out (> flipped to >=)", APP,
           "(uint32_t)(now_us - rx->last_valid_us) > timeout_us(chk)) {",
           "(uint32_t)(now_us - rx->last_valid_us) >= timeout_us(chk)) {", "timeout"),
    Mutant("no_held_sample", "no_time_shift", "a corner without a new frame is not stepped (no held sample)", APP,
           "    } else if (c->has_used) {\n        count(&app->counters.held_samples);\n    }",
           "    } else if (c->has_used) {\n        count(&app->counters.held_samples);\n        return NULL;\n    }",
           "shifts_no_other_corner"),
    Mutant("min_gap_le", "min_gap", "frames exactly 0.6 periods apart count as too fast (< flipped to <=)", APP,
           "(uint32_t)(now_us - rx->last_arrival_us) < chk->min_gap_us;",
           "(uint32_t)(now_us - rx->last_arrival_us) <= chk->min_gap_us;", "0_6_periods"),
    Mutant("no_min_gap", "min_gap", "the minimum inter-arrival check deleted", APP,
           "const bool too_fast = rx->arrived &&", "const bool too_fast = false && rx->arrived &&",
           "0_6_periods or rate or 1000_in_1_ms"),
    Mutant("no_suspect", "min_gap", "a too-fast pair: the first frame of it is still used", APP,
           "                app->corner[chk->corner].suspect = true; /* two senders or a flood: "
           "trust neither frame */\n",
           "", "neither_is_used"),
    Mutant("rate_not_in_bucket", "rate_degrade", "a too-fast frame only counted: no bucket, no reason", APP,
           "reject(app, chk, &n->too_fast, FRAC_APP_E2E_VALID, FRAC_APP_TESTER_TOO_FAST, FRAC_APP_FAULT_TOO_FAST);",
           "count(&n->too_fast);", "rate"),
    Mutant("no_reject_reason", "degrade_reason", "why the newer frames were refused forgotten (degraded as TIMEOUT)",
           APP, "    app->corner[chk->corner].rejected_reason = (uint8_t)reason;\n", "", "4x_rate or alternating"),
    Mutant("no_masquerade_row", "masquerade", "frames on the ECU's own IDs go through the sensor checks instead",
           APP, "    if (chk->kind == (uint8_t)RX_OWN) {", "    if (false) {", "own_transmit_id"),
    Mutant("no_masquerade_bit", "masquerade", "the masquerade status bit never raised", APP,
           "        app->masquerade_held = true;\n", "", "own_transmit_id"),
    Mutant("no_reserved_check", "reserved_bits", "reserved bits not checked", APP,
           "    if (reserved_bits_set(chk, frame->data)) {", "    if (false && reserved_bits_set(chk, frame->data)) {",
           "reserved"),
    Mutant("tester_no_reserved_mask", "tester_reserved", "TesterCmd's reserved-bit mask dropped from its row", APP,
           ".bad_limit = 0u, .reserved = k_reserved_tester,", ".bad_limit = 0u, .reserved = NULL,",
           "reserved_bit_is_refused"),
    Mutant("counter_window_plus_1", "e2e", "a counter advance of 4 accepted (max_delta + 1)", APP,
           "switch (frac_e2e_check_counter(&rx->e2e, frame->data[1], chk->max_delta)) {",
           "switch (frac_e2e_check_counter(&rx->e2e, frame->data[1], (uint8_t)(chk->max_delta + 1u))) {",
           "repeated_jumping"),
    Mutant("no_new_data_as_valid", "e2e_status", "a step without a frame reported VALID", APP,
           "        status = (uint8_t)FRAC_APP_E2E_NO_NEW_DATA;", "        status = (uint8_t)FRAC_APP_E2E_VALID;",
           "e2e_status"),
    Mutant("bucket_no_decrement", "bucket", "accepted frames do not empty the leaky bucket", APP,
           "rx->bad_level - FRAC_APP_BAD_DOWN : 0u", "rx->bad_level : 0u", "one_bad_frame_in_three"),
    Mutant("recovery_at_9", "recovery", "a faulted corner recovers after 9 good frames", APP,
           "if (c->good_streak < FRAC_APP_RECOVERY_FRAMES) {", "if (c->good_streak < FRAC_APP_RECOVERY_FRAMES - 1u) {",
           "recover"),
    Mutant("recovery_not_consecutive", "recovery", "a bad frame does not restart the recovery count", APP,
           "        app->corner[chk->corner].good_streak = 0u; /* recovery needs CONSECUTIVE good frames */\n",
           "", "nine_good_frames"),
    Mutant("no_sensor_fault", "content", "the SensorFault bit ignored", APP, "    if (sf.fault) {", "    if (false) {",
           "sensor_fault"),
    Mutant("no_deflection_step", "plausible_step", "the deflection step limit deleted", APP,
           "    if (abs32(d_change) > FRAC_APP_PLAUS_STEP_DEFLECTION * n ||", "    if (0 ||", "beyond_the_physical"),
    Mutant("velocity_step_ge", "plausible_step", "a velocity change at its limit refused (> flipped to >=)", APP,
           "abs32((int32_t)s->velocity - (int32_t)prev->velocity) > FRAC_APP_PLAUS_STEP_VELOCITY * n) {",
           "abs32((int32_t)s->velocity - (int32_t)prev->velocity) >= FRAC_APP_PLAUS_STEP_VELOCITY * n) {",
           "at_the_physical_limits"),
    Mutant("step_not_scaled", "plausible_step", "the step limits do not scale with lost frames", APP,
           "> FRAC_APP_PLAUS_STEP_VELOCITY * n) {", "> FRAC_APP_PLAUS_STEP_VELOCITY) {", "scale_with_lost_frames"),
    Mutant("rate_tolerance_wide", "plausible_rate", "the rate-consistency tolerance 4x wider", APP,
           "> FRAC_APP_PLAUS_RATE_TOLERANCE + abs32(predicted) / 4) {",
           "> FRAC_APP_PLAUS_RATE_TOLERANCE + abs32(predicted)) {", "contradicting_the_rate"),
    Mutant("stuck_without_others", "stuck", "stuck even when no other corner moves", APP,
           "if (others_moved && ++c->stuck_steps >= FRAC_APP_STUCK_STEPS) {",
           "if (++c->stuck_steps >= FRAC_APP_STUCK_STEPS) {", "stuck or at_rest"),
    Mutant("stuck_early", "stuck", "stuck one step early", APP, "++c->stuck_steps >= FRAC_APP_STUCK_STEPS) {",
           "++c->stuck_steps >= FRAC_APP_STUCK_STEPS - 1u) {", "stuck"),
    Mutant("slew_4x", "slew", "the slew limit 4x higher", OUTPUT,
           "const int32_t step = (s->ramping != 0u) ? FRAC_OUTPUT_RAMP_N : FRAC_OUTPUT_SLEW_N;",
           "const int32_t step = (s->ramping != 0u) ? FRAC_OUTPUT_RAMP_N : 4 * FRAC_OUTPUT_SLEW_N;", "slew"),
    Mutant("no_fault_ramp", "ramp", "a fault steps (slew-limited) instead of ramping to 0 N", APP,
           "        frac_output_ramp(&c->out); /* to 0 N on a ramp, not a step */\n", "", "fault_ramps"),
    Mutant("no_recovery_ramp", "ramp", "a recovered corner jumps back to the law's force", APP,
           "        c->has_used = false;\n        frac_output_ramp(&c->out);\n", "        c->has_used = false;\n",
           "ramps_back_up"),
    Mutant("no_mode_ramp", "mode_ramp", "a mode change steps the forces", APP,
           "        if ((frac_mode_t)m->mode_request != app->law.mode) {\n            ramp_all(app);\n        }\n", "",
           "passive_ramps"),
    Mutant("accept_bad_mac", "secoc_mac", "a frame with a bad MAC is acted on", APP,
           "    if (verdict == FRAC_SECOC_ACCEPTED) {",
           "    if (verdict == FRAC_SECOC_ACCEPTED || verdict == FRAC_SECOC_BAD_MAC) {", "forged_command"),
    Mutant("accept_replay", "secoc_freshness", "replayed and stale frames acted on", APP,
           "    if (verdict == FRAC_SECOC_ACCEPTED) {",
           "    if (verdict == FRAC_SECOC_ACCEPTED || verdict == FRAC_SECOC_REPLAY || verdict == FRAC_SECOC_STALE) {",
           "replayed"),
    Mutant("window_plus_1", "secoc_window", "the freshness window one wider", APP,
           "FRAC_APP_TESTER_FV_BITS, FRAC_APP_TESTER_WINDOW, FRAC_APP_TESTER_RESERVE",
           "FRAC_APP_TESTER_FV_BITS, FRAC_APP_TESTER_WINDOW + 1u, FRAC_APP_TESTER_RESERVE", "window"),
    Mutant("no_tester_gap", "tester_gap", "TesterCmd without a minimum inter-arrival", APP,
           ".min_gap_us = MIN_GAP_US(TESTER_GAP_US),", ".min_gap_us = 0u,", "100_commands"),
    Mutant("lockout_late", "lockout", "the lockout after 9 bad MACs instead of 8", APP,
           "if (++t->failures >= FRAC_APP_TESTER_LOCKOUT_FAILURES) {",
           "if (++t->failures > FRAC_APP_TESTER_LOCKOUT_FAILURES) {", "bad_macs"),
    Mutant("lockout_short", "lockout", "the lockout half as long", APP,
           ">= FRAC_APP_TESTER_LOCKOUT_US) {", ">= FRAC_APP_TESTER_LOCKOUT_US / 2u) {", "bad_macs"),
)

#: the mutants the CI stage runs (tests/python/test_safety_mutation.py): one per family of rule, cheap to build
CI_SAMPLE = ("min_gap_le", "accept_bad_mac", "no_fault_ramp")
