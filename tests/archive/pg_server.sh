#!/usr/bin/env bash
# A throw-away PostgreSQL server for the archive tests: `pg_server.sh start DIR` creates a cluster
# in a new directory under /tmp (initdb, trust authentication for its one user `starbench`; /tmp
# so that the unprivileged server can reach it whatever the build directory's permissions), starts
# it listening on a Unix socket there only (no TCP) with a port number no other socket there uses,
# and writes the connection URL to DIR/url; `pg_server.sh stop DIR` stops it and removes both.
# `pg_server.sh pause DIR` stops the server and keeps its data, `resume DIR` starts it again on the
# same socket (an archive outage, for the continuous push's tests).
# PostgreSQL refuses to run as root, and CI runs as root: then the server runs as the
# unprivileged user `nobody` (created with useradd if the system lacks it), DIR being its own.
set -euo pipefail
action=${1:?usage: pg_server.sh start|stop DIR}
dir=${2:?usage: pg_server.sh start|stop DIR}
bin=${STARBENCH_PG_BIN:-$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -1)}
if [ ! -x "$bin/pg_ctl" ]; then
  echo "pg_server.sh: no PostgreSQL server binaries (Debian package postgresql; scripts/setup.sh)" >&2
  exit 1
fi

as_server() {
  if [ "$(id -u)" -eq 0 ]; then
    setpriv --reuid=nobody --regid=nogroup --clear-groups -- "$@"
  else
    "$@"
  fi
}

case "$action" in
  start)
    mkdir -p "$dir"
    home=$(mktemp -d /tmp/starbench-pg.XXXXXX)
    echo "$home" >"$dir/home"
    dir=$home
    if [ "$(id -u)" -eq 0 ]; then
      getent passwd nobody >/dev/null || useradd --system --no-create-home nobody
      chown nobody "$dir"
    fi
    as_server "$bin/initdb" -D "$dir/data" -U starbench --auth=trust --no-sync -E UTF8 --locale=C >"$dir/initdb.log" 2>&1 ||
      { cat "$dir/initdb.log" >&2; exit 1; }
    # A port number no other local server uses: with TCP off it only names the socket.
    port=$(( 20000 + (RANDOM % 20000) ))
    while [ -e "$dir/.s.PGSQL.$port" ] || [ -e "/tmp/.s.PGSQL.$port" ]; do port=$((port + 1)); done
    echo "-k $dir -p $port -c listen_addresses='' -c fsync=off -c synchronous_commit=off -c full_page_writes=off -c max_connections=40" >"$dir/options"
    as_server "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 -o "$(cat "$dir/options")" \
      start >/dev/null || { cat "$dir/server.log" >&2; exit 1; }
    echo "postgresql:///postgres?host=$dir&port=$port&user=starbench" >"$2/url"
    ;;
  stop)
    home=$(cat "$dir/home" 2>/dev/null || true)
    if [ -n "$home" ] && [ -d "$home/data" ]; then
      as_server "$bin/pg_ctl" -D "$home/data" -m immediate -w stop >/dev/null 2>&1 || true
      rm -rf "$home"
    fi
    rm -rf "$dir"
    ;;
  pause)
    home=$(cat "$dir/home")
    as_server "$bin/pg_ctl" -D "$home/data" -m fast -w stop >/dev/null
    ;;
  resume)
    home=$(cat "$dir/home")
    as_server "$bin/pg_ctl" -D "$home/data" -l "$home/server.log" -w -t 60 -o "$(cat "$home/options")" \
      start >/dev/null || { cat "$home/server.log" >&2; exit 1; }
    ;;
  *) echo "pg_server.sh: unknown action '$action' (start, stop, pause, resume)" >&2; exit 2 ;;
esac
