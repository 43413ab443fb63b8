# expect_error TEXT ARGS...: runs "$probe" ARGS (the caller's variables probe and work) and
# fails the test unless it exits with code 1 and prints TEXT. Sourced by the bench probes'
# test scripts.
expect_error() {
    local text=$1
    shift
    local status=0
    "$probe" "$@" > "$work/err.txt" 2>&1 || status=$?
    if [ "$status" -ne 1 ] || ! grep -q "$text" "$work/err.txt"; then
        echo "$(basename "$probe") $*: expected exit 1 and '$text', got $status:"
        cat "$work/err.txt"
        exit 1
    fi
}
