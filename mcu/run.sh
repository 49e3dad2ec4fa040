#!/usr/bin/env bash
# Builds the Cortex-M4F firmware, runs it under QEMU (mps2-an386) and fails unless it matches the host
# golden file (mcu/golden.txt, checked on the host by tests/tests/mcu_golden.rs). Installs what is missing:
# qemu-system-arm (Debian; replaces a newer qemu-utils, see docs/MCU.md) and the thumbv7em-none-eabihf
# target. Usage: mcu/run.sh [--host] [--m7]   (--host also runs the host golden test first; --m7 also builds
# for target-cpu=cortex-m7, hardware f64, into target/m7 and runs it on QEMU's mps2-an500 Cortex-M7)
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

HOST=0
M7=0
for a in "$@"; do
    case "$a" in
        --host) HOST=1 ;;
        --m7) M7=1 ;;
        *) echo "mcu/run.sh: unknown option $a (expected --host, --m7)" >&2; exit 2 ;;
    esac
done
if [ "$HOST" = 1 ]; then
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
if [ "$M7" = 1 ]; then
    CARGO_TARGET_DIR=target/m7 RUSTFLAGS="-C link-arg=-Tlink.x -C target-cpu=cortex-m7" cargo build --release -j "$JOBS"
    set +e
    timeout 120 qemu-system-arm -cpu cortex-m7 -machine mps2-an500 -nographic \
        -semihosting-config enable=on,target=native -icount shift=0 \
        -kernel target/m7/thumbv7em-none-eabihf/release/rph-mcu 2>&1 | tee "$LOG"
    RC="${PIPESTATUS[0]}"
    set -e
    if [ "$RC" != 0 ] || ! grep -q '^MCU GOLDEN PASS' "$LOG"; then
        echo "mcu/run.sh: QEMU Cortex-M7 run failed (exit $RC)" >&2
        exit 1
    fi
fi
echo "mcu/run.sh: OK"
