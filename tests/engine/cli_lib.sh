# Shared by the cli_*.sh tests (sourced): needs $sonarmap (the binary) and $work (a scratch folder).
fail() { echo "FAIL: $*" >&2; exit 1; }

# `expect_bad_input PATTERN ARGS...`: exit code 1 and PATTERN in a one-line stderr.
expect_bad_input() {
    local pattern="$1"; shift
    local code=0
    "$sonarmap" "$@" >"$work/out.txt" 2>"$work/err.txt" || code=$?
    [ "$code" -eq 1 ] || fail "exit $code, not 1: $* ($(cat "$work/err.txt"))"
    [ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "not one line: $*: $(cat "$work/err.txt")"
    grep -q -- "$pattern" "$work/err.txt" || fail "no '$pattern' in: $(cat "$work/err.txt")"
}
