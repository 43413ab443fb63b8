# SONARMAP_SANITIZE: sanitizers for every target of the build (our code; system libraries stay
# uninstrumented). A comma list of address, undefined, leak (e.g. "address,undefined"); ON means
# address,undefined (the asan preset), OFF or empty none. Thread sanitizer is left out: TBB's
# uninstrumented pools report noise. See docs/c_api.md and scripts/sanitize.sh.
string(TOLOWER "${SONARMAP_SANITIZE}" _sonarmap_sanitize)
if(_sonarmap_sanitize MATCHES "^(on|true|yes|y|1)$")
    set(_sonarmap_sanitize "address,undefined")
elseif(_sonarmap_sanitize MATCHES "^(off|false|no|n|0|)$")
    set(_sonarmap_sanitize "")
endif()
if(_sonarmap_sanitize)
    if(NOT _sonarmap_sanitize MATCHES "^(address|undefined|leak)(,(address|undefined|leak))*$")
        message(FATAL_ERROR "SONARMAP_SANITIZE='${SONARMAP_SANITIZE}': expected a comma list of "
                            "address, undefined, leak (or ON / OFF)")
    endif()
    message(STATUS "sonarmap: sanitizers ${_sonarmap_sanitize}")
    add_compile_options(-fsanitize=${_sonarmap_sanitize} -fno-omit-frame-pointer)
    if(_sonarmap_sanitize MATCHES "undefined")
        # A UB finding stops the program (and fails its test) instead of printing and going on.
        add_compile_options(-fno-sanitize-recover=undefined)
    endif()
    add_link_options(-fsanitize=${_sonarmap_sanitize})
endif()
