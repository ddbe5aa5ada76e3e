# FRAC portable core: the ONE list of library sources.
#
# Used by the host build (static frac_core, shared frac_sil for the Python
# SIL binding) and by the cross build (toolchain files in firmware/cmake/toolchains/).
# Add a new core source (frac_law.c, firmware/generated/*.c, ...) here and
# nowhere else. Every file listed is compiled with the no-float guards of
# firmware/cmake/frac_build_flags.cmake and is covered by the no-float token scan.
#
# Variables set:
#   FRAC_SOURCE_ROOT        absolute path of the repository root
#   FRAC_CORE_SOURCES       absolute paths of the core's C sources
#   FRAC_CORE_INCLUDE_DIRS  public include directories of the core

get_filename_component(FRAC_SOURCE_ROOT "${CMAKE_CURRENT_LIST_DIR}/../.." ABSOLUTE)

set(FRAC_CORE_SOURCES
    ${FRAC_SOURCE_ROOT}/firmware/src/frac_fixed.c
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
)
