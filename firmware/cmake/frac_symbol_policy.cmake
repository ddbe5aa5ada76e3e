# FRAC undefined-symbol policy: what the fixed-point core may not call.
#
# Usable from a normal build and from `cmake -P` scripts. A core object that
# needs any of these symbols has used floating point (soft-float runtime of
# libgcc / compiler-rt / ARM EABI), libm, or the heap:
#
#   soft float   __adddf3 __mulsf3 __floatsidf __fixdfsi __extendsfdf2 __ltdf2 ...
#                __aeabi_dadd __aeabi_fmul __aeabi_i2d __aeabi_d2iz __aeabi_cdcmple ...
#   libm         sqrt exp log pow sin floor fabs ... (and their f / l variants)
#   heap         malloc calloc realloc free aligned_alloc posix_memalign ...
#
# Integer runtime helpers (__aeabi_uldivmod, __udivdi3, __aeabi_llsl, ...),
# memcpy/memset and sanitizer hooks (__asan_*, __ubsan_*) are allowed.
#
# Functions:
#   frac_undefined_symbols(<nm> <file> <out_var>)
#       list of undefined symbol names of an object or archive (via nm -u)
#   frac_symbol_policy_violations(<out_var> <symbol>...)
#       the subset of the given symbols the policy forbids

set(_frac_fp "(sf|df|tf|xf|hf|bf)")
set(FRAC_FORBIDDEN_SYMBOL_REGEXES
    # libgcc / compiler-rt soft float
    "^__(add|sub|mul|div|neg|pow|powi)${_frac_fp}[23]$"
    "^__(eq|ne|ge|gt|le|lt|unord|cmp)${_frac_fp}2$"
    "^__(extend|trunc)${_frac_fp}${_frac_fp}2$"
    "^__fix(uns)?${_frac_fp}(si|di|ti)$"
    "^__float(un)?(si|di|ti)${_frac_fp}$"
    # ARM run-time ABI floating point
    "^__aeabi_[fd](add|sub|rsub|mul|div|neg|sqrt)$"
    "^__aeabi_[fd]cmp(eq|lt|le|ge|gt|un)$"
    "^__aeabi_c[fd]r?cmp(eq|le)$"
    "^__aeabi_[fd]2(iz|uiz|lz|ulz|f|d|h)$"
    "^__aeabi_(i|ui|l|ul)2[fd]$"
    "^__aeabi_h2f$"
    # libm
    "^(sqrt|cbrt|hypot|exp|exp2|expm1|log|log2|log10|log1p|pow|sin|cos|tan|asin|acos|atan|atan2|sinh|cosh|tanh|asinh|acosh|atanh|floor|ceil|round|lround|llround|trunc|rint|lrint|llrint|nearbyint|fabs|fmod|remainder|remquo|ldexp|frexp|modf|scalbn|scalbln|ilogb|logb|fmin|fmax|fdim|fma|copysign|nan|erf|erfc|tgamma|lgamma)[fl]?$"
    # heap
    "^_?(malloc|calloc|realloc|free|aligned_alloc|posix_memalign|memalign|valloc|pvalloc|sbrk|reallocarray)$"
    "^_(malloc|calloc|realloc|free|memalign)_r$"
)
unset(_frac_fp)

function(frac_undefined_symbols nm file out_var)
    execute_process(
        COMMAND "${nm}" -u "${file}"
        RESULT_VARIABLE _rc
        OUTPUT_VARIABLE _out
        ERROR_VARIABLE _err
    )
    if(NOT _rc EQUAL 0)
        message(FATAL_ERROR "FRAC symbol policy: '${nm} -u ${file}' failed (${_rc}): ${_err}")
    endif()
    # Lines look like "                 U __muldf3" (GNU nm and llvm-nm), or
    # "w name" for weak undefined symbols.
    string(REGEX MATCHALL "[^\n]+" _lines "${_out}")
    set(_syms "")
    foreach(_line IN LISTS _lines)
        if(_line MATCHES "^[ \t]*[Uwv][ \t]+([^ \t]+)[ \t]*$")
            list(APPEND _syms "${CMAKE_MATCH_1}")
        endif()
    endforeach()
    list(REMOVE_DUPLICATES _syms)
    set(${out_var} "${_syms}" PARENT_SCOPE)
endfunction()

function(frac_symbol_policy_violations out_var)
    set(_bad "")
    foreach(_sym IN LISTS ARGN)
        foreach(_re IN LISTS FRAC_FORBIDDEN_SYMBOL_REGEXES)
            if(_sym MATCHES "${_re}")
                list(APPEND _bad "${_sym}")
                break()
            endif()
        endforeach()
    endforeach()
    set(${out_var} "${_bad}" PARENT_SCOPE)
endfunction()
