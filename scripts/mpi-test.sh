#!/usr/bin/env bash
# The MPI build's test (issue #20, docs/CLUSTER.md), run by .ci/run:
#  1. a short training under `mpirun -n 2` ships the same bytes as the
#     one-process run of the default build (no MPI in it);
#  2. the same run with rank 1 killed half-way ends with an error (mpirun
#     ends every rank, no hang), and `--resume` on `mpirun -n 1` finishes it
#     with, again, the one-process bytes;
#  3. a 2-session run under `mpirun -n 2` selects the one-process winner.
# Installs Debian's OpenMPI and libclang (for the bindings) when missing.
# Builds only the forage binary with --features mpi, in the release target
# dir the default build already filled (only forage and the MPI crates are
# compiled), then rebuilds the default binary so the target dir is left as
# it was found.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET="${CARGO_TARGET_DIR:-target}"

# The library bindgen loads (clang-sys: libclang.so* or libclang-N*.so*), not
# LLVM's C++ library libclang-cpp.so, which a machine can have without it.
have_libclang() {
  local d
  for d in ${LIBCLANG_PATH:-} /usr/lib/x86_64-linux-gnu /usr/lib/llvm-*/lib /usr/lib64 /usr/lib; do
    [ -d "$d" ] || continue
    if compgen -G "$d/libclang.so*" >/dev/null || compgen -G "$d/libclang-[0-9]*.so*" >/dev/null; then
      return 0
    fi
  done
  return 1
}

if ! command -v mpirun >/dev/null || ! command -v mpicc >/dev/null || ! have_libclang; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    libopenmpi-dev openmpi-bin libclang-dev
fi

tmp="$(mktemp -d /tmp/forage-mpi-test.XXXXXX)"
mp=""
cleanup() {
  # Only the mpirun this script started, by its id.
  if [ -n "$mp" ] && kill -0 "$mp" 2>/dev/null; then kill "$mp" 2>/dev/null || true; fi
  rm -rf "$tmp"
}
trap cleanup EXIT

# Already built binaries may be given instead (FORAGE_BIN: the default build,
# FORAGE_MPI_BIN: the --features mpi one).
if [ -n "${FORAGE_BIN:-}" ] && [ -n "${FORAGE_MPI_BIN:-}" ]; then
  one="$FORAGE_BIN"
  mpi="$FORAGE_MPI_BIN"
else
  # `--test train_team`: a test target, so that dev-dependencies' features are
  # unified as in `cargo test --release` and its build is reused, not redone.
  cargo build --release --bin forage --test train_team
  cp "$TARGET/release/forage" "$tmp/forage-default"
  cargo build --release --features mpi --bin forage --test train_team
  cp "$TARGET/release/forage" "$tmp/forage-mpi"
  cargo build --release --bin forage --test train_team
  one="$tmp/forage-default"
  mpi="$tmp/forage-mpi"
fi
run_mpi() { # run_mpi N args...
  local n="$1"
  shift
  mpirun -n "$n" --oversubscribe --allow-run-as-root "$mpi" "$@" </dev/null
}
# 6 candidates × 2 episodes: 12 episodes a generation, 6 on each of 2 ranks.
# Long enough (about 0.1-0.5 s a generation) to kill a rank half-way.
args=(train --sessions 1 --iterations 10 --popsize 6 --episodes 2 --steps 150
      --hidden 8 --validate-every 4 --validate-episodes 4 --final-episodes 4
      --seed 3 --threads 1)

same() { # same DIR_A DIR_B: the shipped files byte for byte, log.csv but its wall time
  local f
  for f in best.json mean.json finalists.csv config.toml train.json; do
    cmp "$1/$f" "$2/$f" || { echo "FAIL: $2/$f differs from the one-process run"; exit 1; }
  done
  # wall_seconds is column 6 of log.csv.
  if ! diff <(cut -d, -f1-5,7- "$1/log.csv") <(cut -d, -f1-5,7- "$2/log.csv") >/dev/null; then
    echo "FAIL: $2/log.csv differs from the one-process run (wall time aside)"
    exit 1
  fi
}

echo "== one process (default build)"
"$one" "${args[@]}" --out "$tmp/one" >/dev/null

echo "== mpirun -n 2"
t0=$(date +%s%N)
run_mpi 2 "${args[@]}" --out "$tmp/two" >"$tmp/two.out" 2>&1 || { cat "$tmp/two.out"; exit 1; }
grep -q "^ranks           2 MPI processes" "$tmp/two.out" || { cat "$tmp/two.out"; echo "FAIL: not 2 ranks"; exit 1; }
same "$tmp/one" "$tmp/two"
echo "   same bytes as one process ($(( ($(date +%s%N) - t0) / 1000000 )) ms)"

echo "== mpirun -n 2, rank 1 killed half-way"
# mpirun itself in the background (not through run_mpi's subshell): $! is
# mpirun, and the ranks are its children.
mpirun -n 2 --oversubscribe --allow-run-as-root "$mpi" "${args[@]}" --out "$tmp/cut" \
  </dev/null >"$tmp/cut.out" 2>&1 &
mp=$!
# Half-way: once rank 0 has logged 5 of the 10 generations (log.csv: header + rows).
for _ in $(seq 1200); do
  [ "$(cat "$tmp/cut/log.csv" 2>/dev/null | wc -l)" -ge 6 ] && break
  kill -0 "$mp" 2>/dev/null || break
  sleep 0.05
done
victim=""
for p in $(pgrep -P "$mp" || true); do
  if tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=1"; then
    victim=$p
  fi
done
[ -n "$victim" ] || { cat "$tmp/cut.out"; echo "FAIL: no rank 1 to kill (the run ended first?)"; exit 1; }
done_at=$(( $(wc -l <"$tmp/cut/log.csv") - 1 ))
kill -9 "$victim"
k0=$(date +%s%N)
# The run must end by itself, promptly, with an error: no rank left waiting.
for _ in $(seq 600); do kill -0 "$mp" 2>/dev/null || break; sleep 0.1; done
if kill -0 "$mp" 2>/dev/null; then
  echo "FAIL: mpirun still running 60 s after rank 1 was killed (a hang)"
  exit 1
fi
rc=0
wait "$mp" || rc=$?
mp=""
[ "$rc" -ne 0 ] || { echo "FAIL: mpirun exited 0 after rank 1 was killed"; exit 1; }
grep -q "exited on signal 9" "$tmp/cut.out" || { cat "$tmp/cut.out"; echo "FAIL: no clear error"; exit 1; }
echo "   killed after generation $done_at; mpirun exited $rc $(( ($(date +%s%N) - k0) / 1000000 )) ms later: $(grep -m1 'exited on signal' "$tmp/cut.out" | sed 's/^ *//')"
[ -f "$tmp/cut/checkpoint.json" ] || { echo "FAIL: no checkpoint to resume from"; exit 1; }

echo "== mpirun -n 1 --resume"
run_mpi 1 "${args[@]}" --out "$tmp/cut" --resume >/dev/null 2>"$tmp/resume.err" \
  || { cat "$tmp/resume.err"; exit 1; }
same "$tmp/one" "$tmp/cut"
echo "   same bytes as one process"

echo "== 2 sessions, mpirun -n 2"
sargs=(train --sessions 2 --iterations 3 --popsize 4 --episodes 1 --steps 30 --hidden 4
       --validate-every 2 --validate-episodes 2 --final-episodes 4 --seed 5 --threads 1)
"$one" "${sargs[@]}" --out "$tmp/s1" >/dev/null
run_mpi 2 "${sargs[@]}" --out "$tmp/s2" >/dev/null
for f in best.json sessions.csv config.toml; do
  cmp "$tmp/s1/$f" "$tmp/s2/$f" || { echo "FAIL: sessions: $f differs"; exit 1; }
done
echo "   same winner and bytes as one process"
echo "MPI test passed"
