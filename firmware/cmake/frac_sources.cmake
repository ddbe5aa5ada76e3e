# FRAC portable core: the ONE list of library sources.
#
# Used by the host build (static frac_core; shared frac_sil = core + the host
# shared-library port firmware/ports/sil/, for the Python SIL binding) and by
# the cross build (toolchain files in firmware/cmake/toolchains/).
# Add a new core source (frac_law.c, firmware/generated/*.c, ...) here and
# nowhere else. Every file listed is compiled with the no-float guards of
# firmware/cmake/frac_build_flags.cmake and is covered by the no-float token scan.
#
# Variables set:
#   FRAC_SOURCE_ROOT        absolute path of the repository root
#   FRAC_CORE_SOURCES       absolute paths of the core's C sources (law + ECU application)
#   FRAC_SIL_SOURCES        the host shared-library port (firmware/ports/sil/) added to the core in frac_sil
#   FRAC_CORE_INCLUDE_DIRS  public include directories of the core

get_filename_component(FRAC_SOURCE_ROOT "${CMAKE_CURRENT_LIST_DIR}/../.." ABSOLUTE)

set(FRAC_CORE_SOURCES
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_fixed.c
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_fam.c
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_law.c
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_guard.c    # run-time integrity checks of the law's context
    ${FRAC_SOURCE_ROOT}/firmware/generated/frac_fam_tables.c
    ${FRAC_SOURCE_ROOT}/firmware/generated/frac_calibration.c
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_e2e.c
    ${FRAC_SOURCE_ROOT}/firmware/generated/frac_can.c
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_output.c
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_app.c
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_aes.c
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_cmac.c
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_secoc.c
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_xcp.c      # XCP slave protocol layer (docs/xcp.md)
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_xcp_can.c  # XCP on CAN FD framing
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_ecu_xcp.c  # the ECU's XCP binding: map, pages, seed & key (docs/xcp.md 11)
    ${FRAC_SOURCE_ROOT}/firmware/generated/frac_xcp_map.c # generated XCP address map (host/frac/xcp/layout.py)
)

# The public DEVELOPMENT key of the SecOC authenticator (docs/security.md): test and bench images only
# (frac_sil, frac-ecu, the tests), never frac_core.
set(FRAC_DEV_KEY_SOURCES ${FRAC_SOURCE_ROOT}/firmware/keys/frac_secoc_dev_key.c)

# The host shared-library port of frac_sil (Python SIL/HIL binding). Portable C too, but no ECU
# image needs it, so it stays out of the core (and out of the Cortex-M size budget). The in-process
# ECU authenticates TesterCmd with the development key, like frac-ecu on a bench.
set(FRAC_SIL_SOURCES
    ${FRAC_SOURCE_ROOT}/firmware/ports/sil/frac_sil_law.c  # law batches + ABI export (host/frac/sil/law.py)
    ${FRAC_SOURCE_ROOT}/firmware/ports/sil/frac_sil_ecu.c  # the in-process ECU (host/frac/sil/ecu.py)
    ${FRAC_SOURCE_ROOT}/firmware/ports/sil/frac_sil_xcp.c  # its XCP slave (host/frac/sil/xcp.py)
    ${FRAC_DEV_KEY_SOURCES}
)

set(FRAC_CORE_INCLUDE_DIRS
    ${FRAC_SOURCE_ROOT}/firmware/include
    ${FRAC_SOURCE_ROOT}/firmware/generated
)

# Directories the no-float token scan covers (relative to FRAC_SOURCE_ROOT).
set(FRAC_NOFLOAT_SCAN_DIRS
    firmware/src
    firmware/include
    firmware/generated
    firmware/ports/sil
    firmware/keys
)
