#!/usr/bin/env bash
# Builds the Cortex-M4F firmware, runs it under QEMU (mps2-an386) and fails unless it matches the host
# golden file (mcu/golden.txt, checked on the host by tests/tests/mcu_golden.rs). Installs what is missing:
# qemu-system-arm (Debian; replaces a newer qemu-utils, see docs/MCU.md) and the thumbv7em-none-eabihf
# target. Usage: mcu/run.sh [--host]   (--host also runs the host golden test first)
set -euo pipefail
cd "$(dirname "$0")"
JOBS="${CARGO_BUILD_JOBS:-$(nproc)}"

if ! command -v qemu-system-arm >/dev/null; then
    SUDO=""
    if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
    $SUDO apt-get update -qq
    $SUDO apt-get install -y --no-install-recommends qemu-system-arm
fi
if ! rustup target list --installed | grep -qx thumbv7em-none-eabihf; then
    rustup target add thumbv7em-none-eabihf
fi

if [ "${1:-}" = "--host" ]; then
    (cd .. && cargo test -j "$JOBS" -p rph-tests --test mcu_golden)
fi

cargo build --release -j "$JOBS"
LOG="$(mktemp)"
trap 'rm -f "$LOG"' EXIT
set +e
# The runner in .cargo/config.toml: qemu-system-arm ... -icount shift=0 -kernel <elf>; semihosting exit
# code 0 on a match, 1 on a mismatch or panic. A hang is stopped after 120 s.
timeout 120 cargo run --release -j "$JOBS" 2>&1 | tee "$LOG"
RC="${PIPESTATUS[0]}"
set -e
if [ "$RC" != 0 ] || ! grep -q '^MCU GOLDEN PASS' "$LOG"; then
    echo "mcu/run.sh: QEMU run failed (exit $RC)" >&2
    exit 1
fi
echo "mcu/run.sh: OK"
