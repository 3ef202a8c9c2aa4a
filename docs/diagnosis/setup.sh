# Sourced by the scripts beside it: the repository root, the release binary (built first,
# so a script never runs whatever target/release held), a scratch folder removed on exit, and
# run_until.
root=$(cd "$(dirname "$0")/../.." && pwd)
bin="$root/target/release/dem-cli"
cargo build --release -p dem-cli --manifest-path "$root/Cargo.toml"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# run_until PATTERN LOG COMMAND...: runs COMMAND with its stderr in LOG until it exits or LOG
# has a line matching PATTERN, then stops it. truth.sh and baseline.sh read one figure that
# diagnose prints early and need none of the rest of the run.
run_until() {
    _pattern=$1 _log=$2
    shift 2
    : > "$_log"
    "$@" 2> "$_log" &
    _pid=$!
    while kill -0 "$_pid" 2> /dev/null && ! grep -q "$_pattern" "$_log"; do sleep 1; done
    kill "$_pid" 2> /dev/null || true
    wait "$_pid" 2> /dev/null || true
}
