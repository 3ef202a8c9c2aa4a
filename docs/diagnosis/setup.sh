# Sourced by the scripts beside it: the repository root, the release binary (built first,
# so a script never runs whatever target/release held), and a scratch folder removed on exit.
root=$(cd "$(dirname "$0")/../.." && pwd)
bin="$root/target/release/dem-cli"
cargo build --release -p dem-cli --manifest-path "$root/Cargo.toml"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
