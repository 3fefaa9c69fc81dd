#!/usr/bin/env bash
# Soak test: campaigns one after another for MINUTES (default 5) on the served fast bench
# (configs/benches/fast.toml: the simulated instruments served over TCP and a pty inside the
# program, real drivers and transports, steady clock) with every fault class of the bench file
# switched on. Each campaign is 120 random positions (a new seed each time) x 10 samples; a
# campaign that pauses on a fault (lamp failure, over temperature, repeated failures) is resumed.
# Checks, over every session:
#   - PRAGMA integrity_check; every stored position has its commanded angles as planned;
#   - every stored sample lies within its noise bound of the simulated truth: the truth of a
#     position is the mean of the same campaign run fault-free on the same physics in-process on
#     simulated time (the reference), the bound 8 sigma (sigma: the larger of that position's and
#     the pooled reference spread, widened by the reference mean's own error; 8 rather than 6 so
#     that a half-hour soak's ~50k coordinates stay clear of the Gaussian tail). Neighbouring random
#     positions lie pixels apart, a spurious star 12 px off: a sample taken at the wrong position
#     or from the wrong star is far outside;
#   - every fault class injected left its trace as events (or, for damaged bytes, link counters),
#     and every position that took more than one attempt has an event saying why;
#   - no leak: the RSS of each `starbench run/resume` process (program and served instruments),
#     sampled once a second, does not grow after its first 30 s by more than SOAK_RSS_GROWTH_KB
#     (default 8192).
# Exits 1 on any failure; the work directory is kept (printed) for a look.
#   SOAK_LINK_FAULTS=0   only the faults served instruments took before they accepted link-fault
#                        tables (instrument faults: following error, lamp failure, over
#                        temperature, star lost, spurious star, dropped frames)
#   SOAK_STAR_FAULTS=0   without the star simulator's lamp failure and over temperature (see
#                        docs/figures.md: this build applies their instants at power-up, so every
#                        campaign would pause at its first command)
#   STARBENCH=PATH       the program (default build/release/bench/starbench, built if missing)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
minutes=${1:-5}
if ! [[ "$minutes" =~ ^[0-9]+$ ]] || ((minutes < 1)); then
  echo "soak.sh: MINUTES must be a whole number >= 1, not '$minutes'" >&2
  exit 2
fi
command -v sqlite3 >/dev/null || { echo "soak.sh: needs the sqlite3 shell (scripts/setup.sh)" >&2; exit 2; }
exe=${STARBENCH:-$here/build/release/bench/starbench}
if [ -z "${STARBENCH:-}" ] && [ ! -x "$exe" ]; then bash "$here/scripts/build.sh" release starbench; fi
linkFaults=${SOAK_LINK_FAULTS:-1}
starFaults=${SOAK_STAR_FAULTS:-1}
rssGrowthKb=${SOAK_RSS_GROWTH_KB:-8192}
work=$(mktemp -d "${TMPDIR:-/tmp}/starbench-soak.XXXXXX")
echo "soak: ${minutes} min, work directory $work, link faults $([ "$linkFaults" = 1 ] && echo on || echo off), lamp failure and over temperature $([ "$starFaults" = 1 ] && echo on || echo off)"

# --- the bench files: the fast bench with every fault class on, and its fault-free in-process twin
linkTable() {  # $1: the instrument's byte budget (sensor frames are many and long)
  [ "$linkFaults" = 1 ] || return 0
  if [ "$1" = sensor ]; then
    cat <<'T'
drop_probability = 0.002
delay_probability = 0.001
delay_ms = 150
drop_byte_probability = 0.00002
garble_byte_probability = 0.00002
garble_sync_probability = 0.001
garble_length_probability = 0.001
link_drop_probability = 0.0002
link_drop_ms = 300
T
  else
    cat <<'T'
delay_probability = 0.003
delay_ms = 400
drop_probability = 0.003
drop_byte_probability = 0.0002
garble_byte_probability = 0.0002
link_drop_probability = 0.0005
link_drop_ms = 300
T
  fi
}
# A lamp failure or an over temperature pauses the session, and a resumed session is a new
# process with a new power-up: so each campaign gets one of the two (odd seeds the lamp failure,
# even seeds the over temperature), 35 s after power-up, and the session is resumed after it.
benchFile() {  # $1: seed
  cat "$here/configs/benches/fast.toml"
  echo
  echo "[turntable.faults]"
  echo "following_error_axis = \"outer\""
  echo "following_error_at_ms = [20000, 50000, 80000, 110000]"
  linkTable turntable
  echo
  echo "[star_simulator.faults]"
  if [ "$starFaults" = 1 ] && (($1 % 2 == 1)); then echo "lamp_failure_at_ms = [35000]"; fi
  if [ "$starFaults" = 1 ] && (($1 % 2 == 0)); then echo "over_temperature_at_ms = [35000]"; fi
  linkTable star_simulator
  echo
  echo "[sensor.faults]"
  echo "star_lost_probability = 0.01"
  echo "spurious_star_probability = 0.01"
  echo "dropped_frame_probability = 0.01"
  linkTable sensor
}
sed -e 's/^clock = "steady"/clock = "simulated"/' -e 's/^transport = "tcp"/transport = "inprocess"/' \
  -e 's/^transport = "pty"/transport = "inprocess"/' -e '/^port = /d' -e '/^pty_link = /d' \
  "$here/configs/benches/fast.toml" >"$work/reference-bench.toml"

campaignFile() {  # $1: seed
  cat <<T
[campaign]
name = "soak-$1"
[settling]
extra_settle_ms = 20
star_stable_timeout_ms = 5000
[sampling]
samples = 10
max_frames_per_position = 100
max_attempts_per_position = 5
[[procedure]]
type = "random_positions"
name = "soak"
count = 120
seed = $1
outer_min_deg = -8.0
outer_max_deg = 8.0
inner_min_deg = -8.0
inner_max_deg = 8.0
T
}

# Runs the program in the background, samples its RSS once a second into $work/rss/<tag>.
runSampled() {  # $1: tag, then the program's arguments
  local tag=$1
  shift
  "$exe" "$@" --db "$work/soak.sqlite" --quiet >"$work/out/$tag.out" 2>"$work/out/$tag.err" &
  local pid=$! t=0 rc=0
  while kill -0 "$pid" 2>/dev/null; do
    awk -v t=$t '/^VmRSS:/ { print t, $2 }' "/proc/$pid/status" >>"$work/rss/$tag" 2>/dev/null || true
    sleep 1
    t=$((t + 1))
  done
  wait "$pid" || rc=$?
  return $rc
}

mkdir -p "$work/out" "$work/rss"
deadline=$(($(date +%s) + minutes * 60))
campaigns=0 resumes=0 failures=()
seed=1000
while (($(date +%s) < deadline)); do
  seed=$((seed + 1))
  campaignFile "$seed" >"$work/soak-$seed.toml"
  benchFile "$seed" >"$work/soak-bench.toml"
  "$exe" run "$work/soak-$seed.toml" --bench "$work/reference-bench.toml" --db "$work/reference.sqlite" --quiet \
    >/dev/null 2>"$work/out/reference-$seed.err" || { failures+=("reference run $seed failed"); break; }
  rc=0
  runSampled "run-$seed" run "$work/soak-$seed.toml" --bench "$work/soak-bench.toml" || rc=$?
  if ((rc == 2)); then
    echo "soak.sh: the program refused the soak bench: $(cat "$work/out/run-$seed.err")" >&2
    [ "$linkFaults" = 1 ] && echo "soak.sh: (link faults on served instruments not supported by this build? SOAK_LINK_FAULTS=0 runs without them)" >&2
    exit 1
  fi
  campaigns=$((campaigns + 1))
  session=$(tail -1 "$work/out/run-$seed.out" | sed -n 's/^session //p')
  [ -n "$session" ] || { failures+=("campaign $seed: no 'session N' line"); continue; }
  for ((k = 1; k <= 10; ++k)); do
    status=$(sqlite3 -batch -noheader "$work/soak.sqlite" "SELECT status FROM sessions WHERE id = $session")
    [ "$status" = completed ] && break
    resumes=$((resumes + 1))
    runSampled "resume-$seed-$k" resume "$session" --bench "$work/soak-bench.toml" || true
  done
  status=$(sqlite3 -batch -noheader "$work/soak.sqlite" "SELECT status FROM sessions WHERE id = $session")
  [ "$status" = completed ] || failures+=("campaign $seed (session $session) still $status after 10 resumes")
  echo "soak: campaign $campaigns (seed $seed, session $session): $status, $(sqlite3 -batch -noheader "$work/soak.sqlite" \
    "SELECT count(*) FROM events WHERE session_id = $session") events"
done

db="$work/soak.sqlite"
q() { sqlite3 -batch -noheader -separator ' ' "$db" "$@"; }
integrity=$(q "PRAGMA integrity_check" | tr '\n' ' ')
[ "$integrity" = "ok " ] || failures+=("integrity_check: $integrity")

# Truth and bound per (campaign name, position ordinal) from the reference sessions.
read -r checked outside worst angleMismatch unmatched < <(q "
ATTACH '$work/reference.sqlite' AS ref;
WITH refpos AS (
  SELECT s.campaign_file_name AS campaign, p.ordinal AS ordinal, p.id AS id,
         p.commanded_outer_deg AS outer, p.commanded_inner_deg AS inner
  FROM ref.positions p JOIN ref.sequences q ON q.id = p.sequence_id JOIN ref.sessions s ON s.id = q.session_id
  WHERE p.status = 'complete'),
refmean AS (
  SELECT r.campaign, r.ordinal, r.outer, r.inner, avg(x.x_px) AS mx, avg(x.y_px) AS my, count(*) AS n
  FROM refpos r JOIN ref.samples x ON x.position_id = r.id GROUP BY r.id),
refvar AS (
  SELECT m.campaign, m.ordinal, m.outer, m.inner, m.mx, m.my, m.n,
         sum((x.x_px - m.mx) * (x.x_px - m.mx)) / (m.n - 1) AS vx, sum((x.y_px - m.my) * (x.y_px - m.my)) / (m.n - 1) AS vy
  FROM refmean m JOIN refpos r ON r.campaign = m.campaign AND r.ordinal = m.ordinal JOIN ref.samples x ON x.position_id = r.id
  GROUP BY m.campaign, m.ordinal),
pooled AS (SELECT avg(vx) AS px, avg(vy) AS py FROM refvar),
soak AS (
  SELECT s.campaign_file_name AS campaign, p.ordinal AS ordinal, p.commanded_outer_deg AS outer,
         p.commanded_inner_deg AS inner, x.x_px AS x, x.y_px AS y
  FROM positions p JOIN sequences q ON q.id = p.sequence_id JOIN sessions s ON s.id = q.session_id
  JOIN samples x ON x.position_id = p.id WHERE p.status = 'complete'),
judged AS (
  SELECT k.*, v.mx, v.my, v.n, v.outer AS router, v.inner AS rinner,
         ((k.x - v.mx) * (k.x - v.mx)) / (max(v.vx, (SELECT px FROM pooled)) * (1.0 + 1.0 / v.n)) AS zx2,
         ((k.y - v.my) * (k.y - v.my)) / (max(v.vy, (SELECT py FROM pooled)) * (1.0 + 1.0 / v.n)) AS zy2
  FROM soak k LEFT JOIN refvar v ON v.campaign = k.campaign AND v.ordinal = k.ordinal)
SELECT count(*), sum(mx IS NOT NULL AND max(zx2, zy2) > 64.0), printf('%.2f', max(max(zx2, zy2))),
       sum(mx IS NOT NULL AND (abs(outer - router) > 1e-9 OR abs(inner - rinner) > 1e-9)), sum(mx IS NULL)
FROM judged;")
echo "soak: $checked samples checked against the truth: $outside outside 8 sigma (worst |z|^2 = $worst), $angleMismatch commanded angles off the plan, $unmatched without a reference position"
((checked > 0)) || failures+=("no sample stored")
((outside == 0)) || failures+=("$outside samples outside their noise bound (mis-attributed?)")
((angleMismatch == 0)) || failures+=("$angleMismatch samples at commanded angles not as planned")
((unmatched == 0)) || failures+=("$unmatched samples at positions the reference does not have")

# Faults -> events. Positions that needed more than one attempt must say why.
unexplained=$(q "SELECT count(*) FROM positions p WHERE p.attempts > 1 AND NOT EXISTS
                 (SELECT 1 FROM events e WHERE e.position_id = p.id)")
((unexplained == 0)) || failures+=("$unexplained positions retried without an event")
echo "soak: events by kind:"
q "SELECT '  ' || kind || ' (' || device || ', ' || action || '): ' || count(*) || ', e.g. ' || substr(min(message), 1, 160)
   FROM events GROUP BY kind, device, action ORDER BY kind"
dropped=$(q "SELECT coalesce(sum(d), 0) FROM (SELECT max(frames_dropped_on_board) AS d FROM health_frames GROUP BY session_id)")
echo "soak: frames dropped on board (health frames, summed over sessions): $dropped"
read -r crc over malformed incomplete resyncs reconnects < <(q "
  SELECT sum(crc_errors), sum(length_over_bound), sum(malformed), sum(incomplete_dropped), sum(resyncs), sum(reconnects)
  FROM link_counters c WHERE c.id IN (SELECT max(id) FROM link_counters GROUP BY session_id, link_name)")
echo "soak: sensor link (last snapshot of every session, summed): crc_errors ${crc:-0}, length_over_bound ${over:-0}, malformed ${malformed:-0}, incomplete_dropped ${incomplete:-0}, resyncs ${resyncs:-0}, reconnects ${reconnects:-0}"
expectEvents() {  # $1: what, $2: SQL condition on events
  local n
  n=$(q "SELECT count(*) FROM events WHERE $2")
  ((n > 0)) || failures+=("$1 injected but no event ($2)")
}
expectEvents "following error (turntable)" "kind = 'axis_fault'"
if [ "$starFaults" = 1 ]; then
  expectEvents "lamp failure" "kind = 'lamp_failure'"
  expectEvents "over temperature" "kind = 'over_temperature'"
fi
expectEvents "star lost (sensor)" "device = 'sensor' AND kind = 'no_star'"
expectEvents "spurious star (sensor)" "device = 'sensor' AND kind = 'multiple_stars'"
((dropped > 0)) || failures+=("frames dropped on board injected but no health frame counted one")
if [ "$linkFaults" = 1 ]; then
  expectEvents "turntable reply delays, drops, garbles" "device = 'turntable' AND kind IN ('timeout', 'protocol_error', 'disconnected', 'link_resync')"
  expectEvents "star simulator reply delays, drops, garbles" "device = 'star_simulator' AND kind IN ('timeout', 'protocol_error', 'disconnected', 'link_resync')"
  ((${crc:-0} + ${over:-0} + ${malformed:-0} + ${incomplete:-0} > 0)) || failures+=("sensor bytes damaged but no link counter moved")
fi

# RSS: after the first 30 s of each process, the growth stays within the budget.
for f in "$work"/rss/*; do
  [ -f "$f" ] || continue
  read -r first last peak samples < <(awk '$1 >= 30 { if (n == 0) first = $2; last = $2; if ($2 > peak) peak = $2; n++ }
                                          END { print first + 0, last + 0, peak + 0, n + 0 }' "$f")
  if ((samples >= 30)); then
    echo "soak: rss $(basename "$f"): ${first} kB at 30 s, ${last} kB at the end, peak ${peak} kB ($samples samples after the first 30 s)"
    ((peak - first <= rssGrowthKb)) || failures+=("$(basename "$f"): RSS grew by $((peak - first)) kB after its first 30 s")
  fi
done
echo "soak: $campaigns campaigns, $resumes resumes"
if ((${#failures[@]} > 0)); then
  printf 'soak.sh: %s\n' "${failures[@]}" >&2
  echo "soak.sh: FAILED; work directory kept: $work" >&2
  exit 1
fi
echo "soak: ok"
rm -rf "$work"
