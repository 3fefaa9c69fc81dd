#!/usr/bin/env bash
# N kill -9 trials (default 20) of a campaign on the embedded simulated bench: each trial starts
# `starbench run` on a fresh store, SIGKILLs it at a seeded-random moment of the run, resumes the
# session (`starbench resume`, or `run` again when the kill came before the session existed) and
# checks the store: PRAGMA integrity_check, every planned position stored exactly once and
# complete, its sample count and commanded angles as planned, sample indices 0..n-1, the session
# completed and alone in the file. "Planned" is an uninterrupted reference run of the same
# campaign (itself checked against the campaign: 150 positions, outer 0.0004 deg x i, inner 0,
# 20 samples). Prints lost / duplicated / corrupt counts; exits 1 on any.
#   CRASH_SEED=N       seed of the kill moments (default 20261216)
#   CRASH_CAMPAIGN=F   another campaign (then the reference run alone is the plan)
#   STARBENCH=PATH     the program (default build/release/bench/starbench, built if missing)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
trials=${1:-20}
if ! [[ "$trials" =~ ^[0-9]+$ ]] || ((trials < 1)); then
  echo "crash-test.sh: N must be a whole number >= 1, not '$trials'" >&2
  exit 2
fi
command -v sqlite3 >/dev/null || { echo "crash-test.sh: needs the sqlite3 shell (scripts/setup.sh)" >&2; exit 2; }
exe=${STARBENCH:-$here/build/release/bench/starbench}
if [ -z "${STARBENCH:-}" ] && [ ! -x "$exe" ]; then bash "$here/scripts/build.sh" release starbench; fi
campaign=${CRASH_CAMPAIGN:-$here/configs/campaigns/scurve-center-x.toml}
RANDOM=${CRASH_SEED:-20261216}
work=$(mktemp -d "${TMPDIR:-/tmp}/starbench-crash.XXXXXX")
trap 'rm -rf "$work"' EXIT

# One line per stored position of the only session: sequence, ordinal, angles, status, samples,
# and whether its sample indices are exactly 0..n-1.
dumpPositions() {
  sqlite3 -batch -noheader -separator ' ' "$1" "
    SELECT q.ordinal, p.ordinal, printf('%.9f', p.commanded_outer_deg), printf('%.9f', p.commanded_inner_deg),
           p.status, count(s.sample_index),
           CASE WHEN count(s.sample_index) = 0 OR (min(s.sample_index) = 0 AND max(s.sample_index) = count(s.sample_index) - 1)
                THEN 'indices-ok' ELSE 'indices-bad' END
    FROM positions p JOIN sequences q ON q.id = p.sequence_id LEFT JOIN samples s ON s.position_id = p.id
    GROUP BY p.id ORDER BY q.ordinal, p.ordinal;"
}

# The reference: an uninterrupted run, timed to place the kills.
ref="$work/reference.sqlite"
start=$(date +%s%N)
"$exe" run "$campaign" --db "$ref" --quiet >/dev/null 2>"$work/reference.err" || {
  echo "crash-test.sh: the reference run failed:" >&2; cat "$work/reference.err" >&2; exit 1; }
runMs=$((($(date +%s%N) - start) / 1000000))
dumpPositions "$ref" >"$work/plan"
planned=$(wc -l <"$work/plan")
if [ -z "${CRASH_CAMPAIGN:-}" ]; then
  # The reference itself against the campaign's plan.
  awk -v n=150 '{ want = sprintf("0 %d %.9f 0.000000000 complete 20 indices-ok", NR - 1, 0.0004 * (NR - 1));
                  if ($0 != want) { print "crash-test.sh: reference line " NR ": " $0 " (want " want ")"; bad = 1 } }
                END { if (NR != n) { print "crash-test.sh: reference has " NR " positions, want " n; bad = 1 } exit bad }' \
    "$work/plan" >&2
fi
window=$((runMs + 1))  # kill moments uniform in [0, the reference run's duration]
echo "crash-test: $trials trials of $(basename "$campaign") ($planned positions, reference run ${runMs} ms; kills at 0 .. ${window} ms, seed ${CRASH_SEED:-20261216})"

lost=0 duplicated=0 corrupt=0 beforeSession=0 afterComplete=0 midRun=0 redrawn=0
for ((trial = 1; trial <= trials; ++trial)); do
  db="$work/trial-$trial.sqlite"
  # A run that ended before its kill (the machine was faster than for the reference) tests
  # nothing: draw another moment (counted as redrawn; after 20 in a row, keep it and say so).
  for ((draw = 0; draw < 20; ++draw)); do
    rm -f "$db" "$db"-wal "$db"-shm "$db".session-*.log
    delayMs=$(((RANDOM * 32768 + RANDOM) % window))
    "$exe" run "$campaign" --db "$db" --quiet >/dev/null 2>"$work/trial.err" &
    pid=$!
    sleep "$(printf '%d.%03d' $((delayMs / 1000)) $((delayMs % 1000)))"
    kill -9 "$pid" 2>/dev/null || true
    rc=0
    wait "$pid" 2>/dev/null || rc=$?
    ((rc == 0)) || break
    redrawn=$((redrawn + 1))
  done
  session=""
  if [ -f "$db" ]; then session=$(sqlite3 -batch -noheader "$db" "SELECT max(id) FROM sessions" 2>/dev/null || true); fi
  atKill=0
  if [ -n "$session" ]; then
    atKill=$(sqlite3 -batch -noheader "$db" "SELECT count(*) FROM positions WHERE status = 'complete'")
  fi
  status=""
  if [ -n "$session" ]; then status=$(sqlite3 -batch -noheader "$db" "SELECT status FROM sessions WHERE id = $session"); fi
  if ((rc == 0)); then
    what="finished before the kill (20 draws)"
    afterComplete=$((afterComplete + 1))
  elif [ "$status" = "completed" ]; then
    what="killed after the session completed (during the analysis)"
    afterComplete=$((afterComplete + 1))
  elif [ -z "$session" ]; then
    what="killed before the session existed; run again"
    beforeSession=$((beforeSession + 1))
    "$exe" run "$campaign" --db "$db" --quiet >/dev/null 2>"$work/trial.err" || { echo "trial $trial: run again failed: $(cat "$work/trial.err")"; }
    session=$(sqlite3 -batch -noheader "$db" "SELECT max(id) FROM sessions")
  else
    what="killed at $atKill positions; resumed"
    midRun=$((midRun + 1))
    "$exe" resume "$session" --db "$db" --quiet >/dev/null 2>"$work/trial.err" || { echo "trial $trial: resume failed: $(cat "$work/trial.err")"; }
  fi

  bad=""
  integrity=$(sqlite3 -batch -noheader "$db" "PRAGMA integrity_check" 2>&1 | tr '\n' ' ')
  [ "$integrity" = "ok " ] || bad+=" integrity_check: $integrity;"
  sessions=$(sqlite3 -batch -noheader "$db" "SELECT count(*) || ' ' || group_concat(status) FROM sessions")
  [ "$sessions" = "1 completed" ] || bad+=" sessions: $sessions;"
  dumpPositions "$db" >"$work/stored"
  # Keyed by (sequence, ordinal): a key missing is lost, a key twice duplicated, a key whose line
  # differs from the plan (angles, status, sample count, indices) corrupt.
  read -r l d c < <(awk 'NR == FNR { plan[$1 " " $2] = $0; next }
                         { key = $1 " " $2; seen[key]++; if (seen[key] == 1 && (key in plan) && plan[key] != $0) c++
                           if (!(key in plan)) c++ }
                         END { for (k in plan) if (!(k in seen)) l++; for (k in seen) if (seen[k] > 1) d += seen[k] - 1
                               print l + 0, d + 0, c + 0 }' "$work/plan" "$work/stored")
  lost=$((lost + l)) duplicated=$((duplicated + d)) corrupt=$((corrupt + c))
  if [ -n "$bad" ]; then corrupt=$((corrupt + 1)); fi
  if [ -n "$bad" ] || ((l + d + c > 0)); then
    echo "trial $trial (kill at ${delayMs} ms, $what): lost $l, duplicated $d, corrupt $c;$bad"
    cp "$db" "${TMPDIR:-/tmp}/starbench-crash-trial-$trial.sqlite" && echo "  kept as ${TMPDIR:-/tmp}/starbench-crash-trial-$trial.sqlite"
  elif [ -n "${CRASH_VERBOSE:-}" ]; then
    echo "trial $trial (kill at ${delayMs} ms, $what): ok"
  fi
  rm -f "$db" "$db"-wal "$db"-shm "$db".session-*.log
done
echo "crash-test: $trials trials: $midRun killed mid-run and resumed, $beforeSession before the session existed, $afterComplete after the session completed ($redrawn moments redrawn: the run had ended)"
echo "crash-test: lost $lost, duplicated $duplicated, corrupt $corrupt"
((lost + duplicated + corrupt == 0))
