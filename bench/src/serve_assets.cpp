#include "serve_assets.h"

#include <fmt/format.h>

#include "html_escape.h"
#include "report_page.h"

namespace sb::app::serve {
namespace {

constexpr std::string_view kStyle = R"css(
:root { --ink: #1d2733; --muted: #5b6673; --line: #d5dbe1; --accent: #1f6fb2; --bad: #b3261e; --warn: #9a6700; }
* { box-sizing: border-box; }
body { margin: 0; font: 15px/1.45 system-ui, -apple-system, "Segoe UI", sans-serif; color: var(--ink); background: #f6f8fa; }
header { background: #24323f; color: #fff; padding: 10px 24px; }
header a { color: #fff; text-decoration: none; font-weight: 600; }
main { max-width: 1100px; margin: 0 auto; padding: 16px 24px 48px; }
h1 { font-size: 22px; margin: 8px 0 4px; }
h2 { font-size: 17px; margin: 0 0 8px; }
section { background: #fff; border: 1px solid var(--line); border-radius: 6px; padding: 14px 16px; margin: 14px 0; overflow-x: auto; }
#sessions td:nth-child(-n+4) { white-space: nowrap; }
table { border-collapse: collapse; width: 100%; font-size: 14px; }
th, td { text-align: left; padding: 4px 8px; border-bottom: 1px solid var(--line); vertical-align: top; }
th { color: var(--muted); font-weight: 600; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
table.kv th { width: 220px; }
.badge { display: inline-block; padding: 1px 8px; border-radius: 10px; font-size: 13px; background: #e7edf3; }
.badge.running, .badge.paused { background: #d9ecff; color: #0b4f8a; }
.badge.completed { background: #dcf3e3; color: #1a6b37; }
.badge.failed, .badge.aborted { background: #fbe2e0; color: var(--bad); }
.badge.interrupted { background: #fff1c9; color: var(--warn); }
.note { color: var(--muted); font-size: 13px; margin: 4px 0; }
.error { color: var(--bad); }
.bar { height: 12px; background: #e7edf3; border-radius: 6px; overflow: hidden; margin: 4px 0 10px; }
.bar > div { height: 100%; width: 0; background: var(--accent); transition: width 0.4s; }
dl.facts { display: grid; grid-template-columns: repeat(auto-fill, minmax(160px, 1fr)); gap: 6px 16px; margin: 0; }
dl.facts div { border-left: 3px solid var(--line); padding-left: 8px; }
dl.facts dt { color: var(--muted); font-size: 12px; text-transform: uppercase; letter-spacing: 0.04em; }
dl.facts dd { margin: 0; font-size: 17px; font-variant-numeric: tabular-nums; }
svg.plot { width: 100%; height: auto; background: #fff; }
svg.plot text { font: 12px system-ui, sans-serif; fill: var(--ink); }
svg.plot .grid { stroke: #e6eaee; }
svg.plot .axis { stroke: #6b7785; }
pre { background: #f3f5f7; padding: 8px; overflow: auto; max-height: 360px; font-size: 12px; }
details summary { cursor: pointer; color: var(--accent); }
.legend span { margin-right: 16px; font-size: 13px; }
.legend i { display: inline-block; width: 10px; height: 10px; border-radius: 5px; margin-right: 4px; }
)css";

// One script for both pages (body[data-page]). Polls the JSON API; renders with textContent only.
constexpr std::string_view kScript = R"js('use strict';
(function () {
  const state = { polls: 0, errors: [], positions: [], sequences: [], live: false, done: false };
  window.starbench = state;
  const $ = (id) => document.getElementById(id);
  const el = (tag, text, cls) => {
    const e = document.createElement(tag);
    if (text !== undefined && text !== null) e.textContent = String(text);
    if (cls) e.className = cls;
    return e;
  };
  const fmt = (v, digits) => (v === null || v === undefined || !isFinite(v)) ? '–' : Number(v).toFixed(digits);
  const duration = (s) => {
    if (s === null || s === undefined || !isFinite(s)) return '–';
    s = Math.round(s);
    const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), r = s % 60;
    return h > 0 ? `${h} h ${String(m).padStart(2, '0')} min` : m > 0 ? `${m} min ${String(r).padStart(2, '0')} s` : `${r} s`;
  };
  async function getJson(url) {
    const response = await fetch(url, { cache: 'no-store' });
    const body = await response.json();
    if (!response.ok) throw new Error(body.error || `${url}: HTTP ${response.status}`);
    return body;
  }
  function showError(where, error) {
    state.errors.push(`${where}: ${error.message}`);
    const box = $('error');
    if (box) { box.textContent = `${where}: ${error.message}`; box.hidden = false; }
  }
  function clearError() { const box = $('error'); if (box) box.hidden = true; }
  function row(cells, header) {
    const tr = document.createElement('tr');
    for (const c of cells) {
      const td = el(header ? 'th' : 'td', c.text !== undefined ? c.text : c, c.cls);
      if (c.node) { td.textContent = ''; td.appendChild(c.node); }
      tr.appendChild(td);
    }
    return tr;
  }
  function fillTable(table, head, rows) {
    table.replaceChildren();
    const thead = document.createElement('thead');
    thead.appendChild(row(head, true));
    const tbody = document.createElement('tbody');
    for (const r of rows) tbody.appendChild(row(r, false));
    table.append(thead, tbody);
  }
  function badge(status) { return el('span', status, `badge ${status}`); }

  // ---- the sessions list ----
  async function refreshList() {
    try {
      const data = await getJson('/api/sessions');
      state.polls += 1;
      clearError();
      $('store').textContent = data.store;
      const rows = data.sessions.slice().reverse().map((s) => {
        const link = el('a', `session ${s.id}`);
        link.href = `/sessions/${s.id}`;
        return [{ node: link }, { node: badge(s.status) }, s.started_utc, s.ended_utc || '–', s.campaign_file,
          s.bench_file, { text: s.positions_complete, cls: 'num' }, { text: s.samples, cls: 'num' }, s.operator];
      });
      fillTable($('sessions'), ['session', 'status', 'started (UTC)', 'ended (UTC)', 'campaign', 'bench',
        { text: 'positions', cls: 'num' }, { text: 'samples', cls: 'num' }, 'operator'], rows);
      $('empty').hidden = data.sessions.length > 0;
    } catch (e) { showError('sessions', e); }
    setTimeout(refreshList, 3000);
  }

  // ---- one session ----
  const sessionId = Number(document.body.dataset.session);
  const colours = ['#1f6fb2', '#c2410c', '#15803d', '#7c3aed', '#b91c1c', '#0e7490', '#a16207', '#4b5563'];

  function niceTicks(lo, hi, count) {
    if (!(hi > lo)) { hi = lo + 1; lo -= 1; }
    const raw = (hi - lo) / count, p = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map((m) => m * p).find((s) => s >= raw);
    const ticks = [];
    for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) ticks.push(Math.abs(t) < step * 1e-9 ? 0 : t);
    return { ticks, step };
  }
  const tickDigits = (step) => Math.max(0, -Math.floor(Math.log10(step) + 1e-9));

  // Draws series [{name, colour, points: [[x, y]], line}] into an <svg>; returns the points drawn.
  function drawPlot(svg, series, xLabel, yLabel) {
    const W = 760, H = 340, L = 70, R = 16, T = 14, B = 46;
    svg.setAttribute('viewBox', `0 0 ${W} ${H}`);
    svg.replaceChildren();
    const ns = 'http://www.w3.org/2000/svg';
    const add = (tag, attrs, text) => {
      const e = document.createElementNS(ns, tag);
      for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
      if (text !== undefined) e.textContent = text;
      svg.appendChild(e);
      return e;
    };
    const all = series.flatMap((s) => s.points);
    if (all.length === 0) return 0;
    let [x0, x1] = [Math.min(...all.map((p) => p[0])), Math.max(...all.map((p) => p[0]))];
    let [y0, y1] = [Math.min(...all.map((p) => p[1])), Math.max(...all.map((p) => p[1]))];
    const padY = (y1 - y0) * 0.08 || 0.01; y0 -= padY; y1 += padY;
    if (!(x1 > x0)) { x0 -= 0.001; x1 += 0.001; }
    const X = (x) => L + (x - x0) / (x1 - x0) * (W - L - R);
    const Y = (y) => H - B - (y - y0) / (y1 - y0) * (H - T - B);
    const xt = niceTicks(x0, x1, 8), yt = niceTicks(y0, y1, 6);
    for (const t of xt.ticks) {
      add('line', { x1: X(t), x2: X(t), y1: T, y2: H - B, class: 'grid' });
      add('text', { x: X(t), y: H - B + 16, 'text-anchor': 'middle' }, t.toFixed(tickDigits(xt.step)));
    }
    for (const t of yt.ticks) {
      add('line', { x1: L, x2: W - R, y1: Y(t), y2: Y(t), class: 'grid' });
      add('text', { x: L - 6, y: Y(t) + 4, 'text-anchor': 'end' }, t.toFixed(tickDigits(yt.step)));
    }
    if (y0 < 0 && y1 > 0) add('line', { x1: L, x2: W - R, y1: Y(0), y2: Y(0), class: 'axis' });
    add('rect', { x: L, y: T, width: W - L - R, height: H - T - B, fill: 'none', class: 'axis' });
    add('text', { x: (L + W - R) / 2, y: H - 8, 'text-anchor': 'middle' }, xLabel);
    add('text', { x: 16, y: (T + H - B) / 2, 'text-anchor': 'middle', transform: `rotate(-90 16 ${(T + H - B) / 2})` }, yLabel);
    let drawn = 0;
    for (const s of series) {
      if (s.line && s.points.length > 1) {
        add('polyline', { points: s.points.map((p) => `${X(p[0]).toFixed(1)},${Y(p[1]).toFixed(1)}`).join(' '),
          fill: 'none', stroke: s.colour, 'stroke-width': s.dots ? 1 : 2, 'stroke-opacity': s.dots ? 0.45 : 1 });
      }
      if (s.dots !== false) {
        for (const p of s.points) {
          add('circle', { cx: X(p[0]).toFixed(1), cy: Y(p[1]).toFixed(1), r: 2.6, fill: s.colour, class: 'point' });
          drawn += 1;
        }
      }
    }
    return drawn;
  }
  function legend(node, series) {
    node.replaceChildren();
    for (const s of series) {
      const item = el('span', s.name);
      const dot = el('i');
      dot.style.background = s.colour;
      item.prepend(dot);
      node.appendChild(item);
    }
  }

  // Least-squares line of y on x; the residuals are what a linear pixel scale leaves: the S-curve.
  function residuals(points) {
    const n = points.length;
    if (n < 3) return [];
    let sx = 0, sy = 0;
    for (const [x, y] of points) { sx += x; sy += y; }
    const mx = sx / n, my = sy / n;
    let sxx = 0, sxy = 0;
    for (const [x, y] of points) { sxx += (x - mx) * (x - mx); sxy += (x - mx) * (y - my); }
    if (!(sxx > 0)) return [];
    const slope = sxy / sxx;
    return points.map(([x, y]) => [x, y - (my + slope * (x - mx))]);
  }
  function drawLive() {
    const series = [];
    state.sequences.forEach((q, i) => {
      if (q.scanned_axis !== 'outer' && q.scanned_axis !== 'inner') return;
      const outer = q.scanned_axis === 'outer';
      const pts = state.positions
        .filter((p) => p.sequence === q.ordinal && p.status === 'complete' && p.role !== 'reference' && p.mean_x_px !== null)
        .sort((a, b) => a.ordinal - b.ordinal)
        .map((p) => [outer ? p.outer_deg : p.inner_deg, outer ? p.mean_x_px : p.mean_y_px]);
      const r = residuals(pts);
      if (r.length > 0) series.push({ name: `${q.procedure} (${outer ? 'x' : 'y'}, ${r.length} positions)`, colour: colours[i % colours.length], points: r, line: true });
    });
    const svg = $('scurve');
    const drawn = drawPlot(svg, series, 'commanded angle of the scanned axis (deg)', 'mean centroid − straight-line fit (px)');
    svg.dataset.points = String(drawn);
    legend($('scurve-legend'), series);
    $('scurve-note').textContent = drawn > 0
      ? 'Each point: one position\'s mean centroid along the scanned image axis (x for an outer scan, y for an inner one) minus the least-squares line through the positions so far. Refitted as positions arrive.'
      : 'Waiting for three positions of an S-curve scan (outer or inner axis).';
  }
  async function drawAnalysis() {
    const section = $('analysis-plot-section');
    try {
      const data = await getJson(`/api/sessions/${sessionId}/scurve`);
      if (!data.points.length) { section.hidden = true; return; }
      const bySequence = new Map();
      for (const p of data.points) {
        if (!bySequence.has(p.sequence_id)) bySequence.set(p.sequence_id, []);
        bySequence.get(p.sequence_id).push(p);
      }
      const series = [];
      let i = 0;
      for (const [id, pts] of bySequence) {
        const q = state.sequences.find((s) => s.id === id);
        const name = q ? q.procedure : `sequence ${id}`;
        const colour = colours[i++ % colours.length];
        pts.sort((a, b) => a.true_px - b.true_px);
        series.push({ name: `${name}: error`, colour, points: pts.map((p) => [p.true_px, p.error_px]), line: true });
        series.push({ name: `${name}: fitted`, colour: '#111827', points: pts.map((p) => [p.true_px, p.fitted_px]), line: true, dots: false });
      }
      section.hidden = false;
      $('analysis-plot').dataset.points = String(drawPlot($('analysis-plot'), series, 'true position along the scanned image axis (px)', 'centroid error, measured − true (px)'));
      legend($('analysis-legend'), series);
      $('analysis-plot-note').textContent = `Analysis run ${data.run}: the S-curve error against the true position, with the fitted curve.`;
    } catch (e) { showError('analysis plot', e); }
  }

  function renderSession(s) {
    document.title = `starbench session ${s.id} (${s.status})`;
    $('title').textContent = `Session ${s.id}: ${s.campaign_file}`;
    const line = $('status-line');
    line.replaceChildren(badge(s.status), el('span', ` started ${s.started_utc}` + (s.ended_utc ? `, ended ${s.ended_utc}` : '') + (s.status_reason ? ` — ${s.status_reason}` : '')));
    if (s.writer) line.appendChild(el('span', ` — being written by PID ${s.writer.pid} on ${s.writer.host}`, 'note'));
    const p = s.provenance;
    const kv = [['campaign file', p.campaign_file], ['campaign SHA-256', p.campaign_sha256], ['bench file', p.bench_file],
      ['bench SHA-256', p.bench_sha256], ['software version', p.software_version], ['operator', p.operator], ['notes', p.notes],
      ['turntable', p.turntable_idn], ['star simulator', p.star_simulator_idn],
      ['sensor', `${p.sensor.model} serial ${p.sensor.serial}, ${p.sensor.frame_rate_hz} Hz, exposure ${p.sensor.exposure_us} µs`],
      ['plan', s.plan ? `${s.plan.positions} positions, ${s.plan.samples} samples (${s.plan.clock} clock)` : 'not known'],
      ['stored', `${s.counts.sequences} sequences, ${s.counts.positions} positions (${s.counts.positions_failed} failed), ${s.counts.samples} samples, ${s.counts.raw_windows} raw windows, ${s.counts.health_frames} health frames, ${s.counts.events} events, ${s.counts.analysis_runs} analysis runs`]];
    const table = $('provenance');
    table.replaceChildren();
    for (const [k, v] of kv) {
      const tr = document.createElement('tr');
      tr.append(el('th', k), el('td', v));
      table.appendChild(tr);
    }
    $('campaign-text').textContent = p.campaign_text;
    $('bench-text').textContent = p.bench_text;
    fillTable($('sequences'), ['#', 'procedure', 'scanned axis', 'parameters'],
      s.sequences.map((q) => [q.ordinal, q.procedure, q.scanned_axis, JSON.stringify(q.parameters)]));
    renderAnalysis(s);
  }
  function renderAnalysis(s) {
    const box = $('analysis');
    box.replaceChildren();
    if (s.analysis_runs.length === 0) {
      box.appendChild(el('p', s.live ? 'The session is analysed when its run ends.' : 'No analysis stored (starbench analyse stores one).', 'note'));
      return;
    }
    for (const run of s.analysis_runs.slice().reverse()) {
      box.appendChild(el('h3', `Analysis run ${run.id} — ${run.created_utc}, ${run.software_version}${run.model_source ? ', model ' + run.model_source : ''}`));
      const r = run.result || {};
      if (Array.isArray(r.sequences) && r.sequences.length) {
        const t = document.createElement('table');
        fillTable(t, ['S-curve scan', 'axis', { text: 'positions', cls: 'num' }, { text: 'amplitude (px)', cls: 'num' }, { text: 'phase (rad, vs estimated position)', cls: 'num' },
          { text: 'std before (px)', cls: 'num' }, { text: 'std after (px)', cls: 'num' }, { text: 'improvement (%)', cls: 'num' }],
        r.sequences.map((q) => [q.name, q.axis, { text: q.positions, cls: 'num' }, { text: fmt(q.amplitude_px, 4), cls: 'num' }, { text: fmt(q.phase_rad, 3), cls: 'num' },
          { text: fmt(q.std_before_px, 4), cls: 'num' }, { text: fmt(q.std_after_px, 4), cls: 'num' }, { text: fmt(q.improvement_pct, 1), cls: 'num' }]));
        box.appendChild(t);
      }
      if (Array.isArray(r.random_error) && r.random_error.length) {
        const t = document.createElement('table');
        fillTable(t, ['random positions', { text: 'positions', cls: 'num' }, { text: 'x (px)', cls: 'num' }, { text: 'y (px)', cls: 'num' }, { text: 'CRLB x (px)', cls: 'num' }, { text: 'CRLB y (px)', cls: 'num' }],
          r.random_error.map((q) => [q.name, { text: q.positions, cls: 'num' }, { text: fmt(q.x_px, 4), cls: 'num' }, { text: fmt(q.y_px, 4), cls: 'num' }, { text: fmt(q.crlb_x_px, 4), cls: 'num' }, { text: fmt(q.crlb_y_px, 4), cls: 'num' }]));
        box.appendChild(t);
      }
      if (Array.isArray(r.not_computed) && r.not_computed.length) {
        const ul = document.createElement('ul');
        for (const n of r.not_computed) ul.appendChild(el('li', `not computed: ${n.what} — ${n.why}`, 'note'));
        box.appendChild(ul);
      }
      const details = document.createElement('details');
      details.append(el('summary', 'the whole result and its options (JSON)'), el('pre', JSON.stringify({ options: run.options, result: run.result }, null, 2)));
      box.appendChild(details);
    }
  }
  function renderProgress(g) {
    $('progress-title').textContent = g.live ? 'Live progress' : 'Progress';
    $('positions-done').textContent = g.positions_planned !== null ? `${g.positions_complete} / ${g.positions_planned}` : String(g.positions_complete);
    $('bar-fill').style.width = `${Math.min(100, 100 * (g.fraction || 0)).toFixed(1)}%`;
    $('samples').textContent = g.samples_planned !== null ? `${g.samples} / ${g.samples_planned}` : String(g.samples);
    const simulated = g.clock === 'simulated' ? ' (simulated time)' : '';
    $('rate').textContent = g.rate_positions_per_min !== null ? `${fmt(g.rate_positions_per_min, 1)} pos/min${simulated}` : '–';
    $('elapsed').textContent = `${duration(g.elapsed_s)}${simulated}`;
    $('eta').textContent = g.live ? `${duration(g.eta_s)}${simulated}` : '–';
    $('faults').textContent = `${g.warnings} warnings · ${g.errors} errors`;
    $('failed').textContent = String(g.positions_failed);
    fillTable($('links'), ['link', { text: 'bytes', cls: 'num' }, { text: 'frames', cls: 'num' }, { text: 'CRC errors', cls: 'num' }, { text: 'malformed', cls: 'num' },
      { text: 'dropped', cls: 'num' }, { text: 'resyncs', cls: 'num' }, { text: 'reconnects', cls: 'num' }],
    g.link_counters.map((c) => [c.link, { text: c.bytes_received, cls: 'num' }, { text: c.frames_accepted, cls: 'num' }, { text: c.crc_errors, cls: 'num' },
      { text: c.malformed + c.length_over_bound + c.unknown_type, cls: 'num' }, { text: c.incomplete_dropped, cls: 'num' }, { text: c.resyncs, cls: 'num' }, { text: c.reconnects, cls: 'num' }]));
    $('updated').textContent = `updated ${new Date().toLocaleTimeString()}` + (g.live ? ' — polling every second' : '');
  }
  function renderEvents(data) {
    fillTable($('events'), ['host time (s)', 'severity', 'kind', 'device', 'message', 'action'],
      data.events.map((e) => [fmt(e.host_time_ns * 1e-9, 3), { node: el('span', e.severity, e.severity === 'info' ? '' : e.severity === 'error' ? 'error' : 'warn') }, e.kind, e.device, e.message, e.action]));
    $('events-empty').hidden = data.events.length > 0;
  }
  async function fetchPositions() {
    for (;;) {
      const data = await getJson(`/api/sessions/${sessionId}/positions?since=${state.positions.length}`);
      for (const p of data.positions) state.positions[p.index] = p;
      if (!data.more) return data.live;
    }
  }
  let sessionRefreshes = 0;
  async function pollSession() {
    try {
      const [session, progress, events] = await Promise.all([
        // The session itself (status, counts, analysis) every fifth poll while live: it changes slowly.
        (!state.live || state.sequences.length === 0 || state.polls % 5 === 0) ? getJson(`/api/sessions/${sessionId}`) : Promise.resolve(null),
        getJson(`/api/sessions/${sessionId}/progress`), getJson(`/api/sessions/${sessionId}/events`)]);
      const live = await fetchPositions();
      state.polls += 1;
      clearError();
      if (session) { state.sequences = session.sequences; renderSession(session); }
      renderProgress(progress);
      renderEvents(events);
      drawLive();
      if (state.live && !live) sessionRefreshes = 0;  // just ended: read the session (its analysis) again
      state.live = live && progress.live;
      // Ended while watched: the session's page is now its report (not reloaded under the reader).
      $('report-ready').hidden = state.live || $('no-report') !== null;
      if (!state.live) {
        if (sessionRefreshes === 0 || (session && session.analysis_runs.length === 0 && sessionRefreshes < 5)) {
          sessionRefreshes += 1;
          await drawAnalysis();
          setTimeout(pollSession, 2000);
          return;
        }
        state.done = true;
        return;
      }
    } catch (e) { showError('session', e); }
    setTimeout(pollSession, 1000);
  }

  if (document.body.dataset.page === 'sessions') refreshList();
  if (document.body.dataset.page === 'session') pollSession();
})();
)js";

std::string pageShell(std::string_view title, std::string_view bodyAttributes, std::string_view content,
                      std::string_view extraHead = {}) {
  return fmt::format(
      "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<link rel=\"icon\" href=\"data:,\">\n"
      "<title>{}</title>\n<link rel=\"stylesheet\" href=\"/static/style.css\">\n{}</head>\n"
      "<body {}>\n<header><a href=\"/\">starbench</a></header>\n<main>\n"
      "<p id=\"error\" class=\"error\" hidden></p>\n{}</main>\n"
      "<script src=\"/static/app.js\"></script>\n</body>\n</html>\n",
      title, extraHead, bodyAttributes, content);
}

}  // namespace

std::optional<Asset> findAsset(std::string_view name) {
  if (name == "app.js") return Asset{"text/javascript; charset=utf-8", kScript};
  if (name == "style.css") return Asset{"text/css; charset=utf-8", kStyle};
  if (name == "report.css") return Asset{"text/css; charset=utf-8", report::reportContentStyle()};
  return std::nullopt;
}

std::string indexHtml() {
  return pageShell(
      "starbench sessions", "data-page=\"sessions\"",
      "<h1>Sessions</h1>\n<p class=\"note\">Store <span id=\"store\"></span> (read-only). The list "
      "refreshes every 3 s.</p>\n"
      "<section><table id=\"sessions\"></table>\n"
      "<p id=\"empty\" class=\"note\" hidden>The store has no sessions yet.</p></section>\n");
}

std::string sessionHtml(std::int64_t session, std::string_view noReport) {
  return pageShell(
      fmt::format("starbench session {}", session),
      fmt::format("data-page=\"session\" data-session=\"{}\"", session),
      fmt::format(R"html(<h1 id="title">Session {0}</h1>
<p id="status-line"></p>
<p id="report-ready" class="note" hidden>The session has ended: <a href="/sessions/{0}">its report</a>.</p>{1}
<section id="progress">
<h2 id="progress-title">Progress</h2>
<div class="bar"><div id="bar-fill"></div></div>
<dl class="facts">
<div><dt>Positions</dt><dd id="positions-done">–</dd></div>
<div><dt>Samples</dt><dd id="samples">–</dd></div>
<div><dt>Rate</dt><dd id="rate">–</dd></div>
<div><dt>Elapsed</dt><dd id="elapsed">–</dd></div>
<div><dt>ETA</dt><dd id="eta">–</dd></div>
<div><dt>Faults</dt><dd id="faults">–</dd></div>
<div><dt>Failed positions</dt><dd id="failed">–</dd></div>
</dl>
<table id="links"></table>
<p id="updated" class="note"></p>
</section>
<section>
<h2>S-curve as measured</h2>
<svg id="scurve" class="plot" role="img" aria-label="S-curve of the stored positions" data-points="0"></svg>
<div id="scurve-legend" class="legend"></div>
<p id="scurve-note" class="note"></p>
</section>
<section id="analysis-plot-section" hidden>
<h2>S-curve of the stored analysis</h2>
<svg id="analysis-plot" class="plot" role="img" aria-label="S-curve error against the true position" data-points="0"></svg>
<div id="analysis-legend" class="legend"></div>
<p id="analysis-plot-note" class="note"></p>
</section>
<section>
<h2>Analysis</h2>
<div id="analysis"></div>
</section>
<section>
<h2>Provenance</h2>
<table id="provenance" class="kv"></table>
<details><summary>campaign file as stored</summary><pre id="campaign-text"></pre></details>
<details><summary>bench configuration as stored</summary><pre id="bench-text"></pre></details>
</section>
<section>
<h2>Sequences</h2>
<table id="sequences"></table>
</section>
<section>
<h2>Events</h2>
<table id="events"></table>
<p id="events-empty" class="note" hidden>No events.</p>
</section>
)html",
                  session,
                  noReport.empty() ? std::string()
                                   : "\n<p id=\"no-report\" class=\"error\">No report of this session: " +
                                         htmlEscape(noReport) + "</p>"));
}

std::string finishedSessionHtml(std::int64_t session, std::string_view reportBody) {
  return pageShell(
      fmt::format("starbench session {}", session),
      fmt::format("data-page=\"report\" data-session=\"{}\"", session),
      fmt::format(
          "<p class=\"report-links\">The rendered report: <a id=\"report-link\" "
          "href=\"/sessions/{0}/report/index.html\">index.html</a> (the page <code>starbench report {0} "
          "--out DIR</code> writes; each figure links its SVG), or <a id=\"report-download\" "
          "href=\"/sessions/{0}/report.tar\" download>download it</a> (tar: index.html with every "
          "figure as PNG and SVG) &middot; the session as "
          "<a href=\"/api/sessions/{0}\">JSON</a> &middot; <a href=\"/\">all sessions</a></p>\n"
          "<div class=\"report\">\n{1}</div>\n",
          session, reportBody),
      "<link rel=\"stylesheet\" href=\"/static/report.css\">\n");
}

std::string notFoundHtml(std::string_view message) {
  return pageShell("starbench: not found", "data-page=\"none\"",
                   fmt::format("<h1>Not found</h1>\n<p>{}</p>\n<p><a href=\"/\">All sessions</a></p>\n",
                               htmlEscape(message)));
}

}  // namespace sb::app::serve
