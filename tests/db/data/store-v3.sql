-- A version-3 store: tests/db/data/store-v2.sql upgraded by the landed migration 3's SQL (the
-- text of kSchemaV3 in db/src/schema.cpp), then one analysis run of session 1 with one S-curve
-- point. 2 sessions, 4 positions x 3 samples each, one event, one analysis result, one run. Used by
-- tests/db/store_sharing_test.cpp to check the upgrade to v4 (every session gets a UUID in place).
PRAGMA user_version = 3;
PRAGMA foreign_keys=OFF;
BEGIN TRANSACTION;
CREATE TABLE sequences (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  ordinal INTEGER NOT NULL,
  procedure_name TEXT NOT NULL,
  scanned_axis TEXT NOT NULL CHECK (scanned_axis IN ('outer', 'inner', 'both', 'none')),
  parameters_json TEXT NOT NULL CHECK (json_valid(parameters_json)),
  UNIQUE (session_id, ordinal)
);
INSERT INTO sequences VALUES(1,1,0,'center-x','outer','{"approach":"positive","axis":"outer","count":4,"hold_deg":0.0,"name":"center-x","overshoot_deg":0.01,"samples":3,"start_deg":0.0,"step_deg":0.0004,"type":"scurve"}');
INSERT INTO sequences VALUES(2,2,0,'center-x','outer','{"approach":"positive","axis":"outer","count":4,"hold_deg":0.0,"name":"center-x","overshoot_deg":0.01,"samples":3,"start_deg":0.0,"step_deg":0.0004,"type":"scurve"}');
CREATE TABLE positions (
  id INTEGER PRIMARY KEY,
  sequence_id INTEGER NOT NULL REFERENCES sequences(id),
  ordinal INTEGER NOT NULL,
  commanded_outer_deg REAL NOT NULL,
  commanded_inner_deg REAL NOT NULL,
  readback_outer_deg REAL,
  readback_inner_deg REAL,
  star_magnitude REAL,
  star_band_lo_nm INTEGER,
  star_band_hi_nm INTEGER,
  star_status_bits INTEGER,
  settle_time_ns INTEGER NOT NULL,
  started_host_ns INTEGER NOT NULL,
  finished_host_ns INTEGER NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('complete', 'failed')),
  attempts INTEGER NOT NULL CHECK (attempts >= 1),
  UNIQUE (sequence_id, ordinal)
);
INSERT INTO positions VALUES(1,1,0,0.0,0.0,0.0,0.0,4.0,560,820,3,277000000,2112000000,3742204164,'complete',1);
INSERT INTO positions VALUES(2,1,1,0.00040000000000000001916,0.0,0.00040000000000000001916,0.0,4.0,560,820,3,214000000,3742204164,5142092988,'complete',1);
INSERT INTO positions VALUES(3,1,2,0.00080000000000000003833,0.0,0.00080000000000000003833,0.0,4.0,560,820,3,214000000,5142092988,6542266980,'complete',1);
INSERT INTO positions VALUES(4,1,3,0.0011999999999999998948,0.0,0.0011999999999999998948,0.0,4.0,560,820,3,214000000,6542266980,7942060550,'complete',1);
INSERT INTO positions VALUES(5,2,0,0.0,0.0,0.0,0.0,4.0,560,820,3,277000000,2112000000,3742204164,'complete',1);
INSERT INTO positions VALUES(6,2,1,0.00040000000000000001916,0.0,0.00040000000000000001916,0.0,4.0,560,820,3,214000000,3742204164,5142092988,'complete',1);
INSERT INTO positions VALUES(7,2,2,0.00080000000000000003833,0.0,0.00080000000000000003833,0.0,4.0,560,820,3,214000000,5142092988,6542266980,'complete',1);
INSERT INTO positions VALUES(8,2,3,0.0011999999999999998948,0.0,0.0011999999999999998948,0.0,4.0,560,820,3,214000000,6542266980,7942060550,'complete',1);
CREATE TABLE samples (
  position_id INTEGER NOT NULL REFERENCES positions(id),
  sample_index INTEGER NOT NULL,
  frame_counter INTEGER NOT NULL,
  sensor_time_us INTEGER NOT NULL,
  host_time_ns INTEGER NOT NULL,
  exposure_us INTEGER NOT NULL,
  sensor_status INTEGER NOT NULL,
  star_count INTEGER NOT NULL,
  x_px REAL NOT NULL,
  y_px REAL NOT NULL,
  grey_sum INTEGER NOT NULL,
  peak INTEGER NOT NULL,
  pixel_count INTEGER NOT NULL,
  flags INTEGER NOT NULL,
  PRIMARY KEY (position_id, sample_index)
) WITHOUT ROWID;
INSERT INTO samples VALUES(1,0,201,40270000,3342035379,140000,0,1,511.64515686035156251,511.49821472167968749,279,91,4,0);
INSERT INTO samples VALUES(1,1,202,40470000,3542546934,140000,0,1,511.64389038085937499,511.50718688964843749,278,91,4,0);
INSERT INTO samples VALUES(1,2,203,40670000,3742204164,140000,0,1,511.6425933837890625,511.50541687011718749,277,90,4,0);
INSERT INTO samples VALUES(2,0,208,41670000,4742455195,140000,0,1,511.6678619384765625,511.50357055664062498,280,94,4,0);
INSERT INTO samples VALUES(2,1,209,41870000,4942506702,140000,0,1,511.673828125,511.50895690917968748,279,96,4,0);
INSERT INTO samples VALUES(2,2,210,42070000,5142092988,140000,0,1,511.67266845703125001,511.49999999999999997,278,94,4,0);
INSERT INTO samples VALUES(3,0,215,43070000,6141904560,140000,0,1,511.70036315917968748,511.50541687011718749,277,97,4,0);
INSERT INTO samples VALUES(3,1,216,43270000,6342181643,140000,0,1,511.69258117675781249,511.49822998046874998,283,98,4,0);
INSERT INTO samples VALUES(3,2,217,43470000,6542266980,140000,0,1,511.6928558349609375,511.50357055664062498,280,98,4,0);
INSERT INTO samples VALUES(4,0,222,44470000,7542277602,140000,0,1,511.72401428222656248,511.50537109374999999,279,102,4,0);
INSERT INTO samples VALUES(4,1,223,44670000,7742032155,140000,0,1,511.72143554687499998,511.50714111328124998,280,102,4,0);
INSERT INTO samples VALUES(4,2,224,44870000,7942060550,140000,0,1,511.71885681152343748,511.5017852783203125,281,101,4,0);
INSERT INTO samples VALUES(5,0,201,40270000,3342035379,140000,0,1,511.64515686035156251,511.49821472167968749,279,91,4,0);
INSERT INTO samples VALUES(5,1,202,40470000,3542546934,140000,0,1,511.64389038085937499,511.50718688964843749,278,91,4,0);
INSERT INTO samples VALUES(5,2,203,40670000,3742204164,140000,0,1,511.6425933837890625,511.50541687011718749,277,90,4,0);
INSERT INTO samples VALUES(6,0,208,41670000,4742455195,140000,0,1,511.6678619384765625,511.50357055664062498,280,94,4,0);
INSERT INTO samples VALUES(6,1,209,41870000,4942506702,140000,0,1,511.673828125,511.50895690917968748,279,96,4,0);
INSERT INTO samples VALUES(6,2,210,42070000,5142092988,140000,0,1,511.67266845703125001,511.49999999999999997,278,94,4,0);
INSERT INTO samples VALUES(7,0,215,43070000,6141904560,140000,0,1,511.70036315917968748,511.50541687011718749,277,97,4,0);
INSERT INTO samples VALUES(7,1,216,43270000,6342181643,140000,0,1,511.69258117675781249,511.49822998046874998,283,98,4,0);
INSERT INTO samples VALUES(7,2,217,43470000,6542266980,140000,0,1,511.6928558349609375,511.50357055664062498,280,98,4,0);
INSERT INTO samples VALUES(8,0,222,44470000,7542277602,140000,0,1,511.72401428222656248,511.50537109374999999,279,102,4,0);
INSERT INTO samples VALUES(8,1,223,44670000,7742032155,140000,0,1,511.72143554687499998,511.50714111328124998,280,102,4,0);
INSERT INTO samples VALUES(8,2,224,44870000,7942060550,140000,0,1,511.71885681152343748,511.5017852783203125,281,101,4,0);
CREATE TABLE raw_windows (
  id INTEGER PRIMARY KEY,
  position_id INTEGER NOT NULL REFERENCES positions(id),
  frame_counter INTEGER NOT NULL,
  star_index INTEGER NOT NULL,
  col0 INTEGER NOT NULL,
  row0 INTEGER NOT NULL,
  width_px INTEGER NOT NULL CHECK (width_px >= 1),
  height_px INTEGER NOT NULL CHECK (height_px >= 1),
  pixels_u16le BLOB NOT NULL CHECK (length(pixels_u16le) = 2 * width_px * height_px)
);
CREATE TABLE health_frames (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  position_id INTEGER REFERENCES positions(id),
  host_time_ns INTEGER NOT NULL,
  sensor_time_us INTEGER NOT NULL,
  temperature_centi_c INTEGER NOT NULL,
  sensor_status INTEGER NOT NULL,
  frames_dropped_on_board INTEGER NOT NULL
);
INSERT INTO health_frames VALUES(1,1,2,4999900002,42000000,2400,0,0);
INSERT INTO health_frames VALUES(2,1,3,5999880002,43000000,2400,0,0);
INSERT INTO health_frames VALUES(3,2,6,4999900002,42000000,2400,0,0);
INSERT INTO health_frames VALUES(4,2,7,5999880002,43000000,2400,0,0);
CREATE TABLE link_counters (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  position_id INTEGER REFERENCES positions(id),
  host_time_ns INTEGER NOT NULL,
  link_name TEXT NOT NULL,
  bytes_received INTEGER NOT NULL,
  frames_accepted INTEGER NOT NULL,
  star_lists INTEGER NOT NULL,
  star_windows INTEGER NOT NULL,
  health_frames INTEGER NOT NULL,
  crc_errors INTEGER NOT NULL,
  length_over_bound INTEGER NOT NULL,
  malformed INTEGER NOT NULL,
  unknown_type INTEGER NOT NULL,
  incomplete_dropped INTEGER NOT NULL,
  resyncs INTEGER NOT NULL,
  bytes_discarded INTEGER NOT NULL,
  reconnects INTEGER NOT NULL
);
INSERT INTO link_counters VALUES(1,1,1,3742204164,'sensor',126,3,3,0,0,0,0,0,0,0,0,0,0);
INSERT INTO link_counters VALUES(2,1,2,5142092988,'sensor',317,8,7,0,1,0,0,0,0,0,0,0,0);
INSERT INTO link_counters VALUES(3,1,3,6542266980,'sensor',508,13,11,0,2,0,0,0,0,0,0,0,0);
INSERT INTO link_counters VALUES(4,1,4,7942060550,'sensor',676,17,15,0,2,0,0,0,0,0,0,0,0);
INSERT INTO link_counters VALUES(5,1,NULL,7947060550,'sensor',676,17,15,0,2,0,0,0,0,0,0,0,0);
INSERT INTO link_counters VALUES(6,2,5,3742204164,'sensor',126,3,3,0,0,0,0,0,0,0,0,0,0);
INSERT INTO link_counters VALUES(7,2,6,5142092988,'sensor',317,8,7,0,1,0,0,0,0,0,0,0,0);
INSERT INTO link_counters VALUES(8,2,7,6542266980,'sensor',508,13,11,0,2,0,0,0,0,0,0,0,0);
INSERT INTO link_counters VALUES(9,2,8,7942060550,'sensor',676,17,15,0,2,0,0,0,0,0,0,0,0);
INSERT INTO link_counters VALUES(10,2,NULL,7947060550,'sensor',676,17,15,0,2,0,0,0,0,0,0,0,0);
CREATE TABLE clock_estimates (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  position_id INTEGER REFERENCES positions(id),
  host_time_ns INTEGER NOT NULL,
  offset_ns REAL NOT NULL,
  drift_ppm REAL NOT NULL,
  samples INTEGER NOT NULL,
  residual_std_ns REAL NOT NULL,
  valid INTEGER NOT NULL CHECK (valid IN (0, 1))
);
INSERT INTO clock_estimates VALUES(1,1,1,3742204164,-37001998621.0,99.999999999999985792,3,208116.94552983107859,0);
INSERT INTO clock_estimates VALUES(2,1,2,5142092988,-36999255702.699996948,32.005000000000002557,7,222077.63986975917942,0);
INSERT INTO clock_estimates VALUES(3,1,3,6542266980,-36996079892.978569029,-46.721071428571427476,11,223333.29992417266475,1);
INSERT INTO clock_estimates VALUES(4,1,4,7942060550,-36996079892.978569029,-46.721071428571427476,15,212114.06227955094073,1);
INSERT INTO clock_estimates VALUES(5,1,NULL,7947060550,-36996079892.978569029,-46.721071428571427476,15,212114.06227955094073,1);
INSERT INTO clock_estimates VALUES(6,2,5,3742204164,-37001998621.0,99.999999999999985792,3,208116.94552983107859,0);
INSERT INTO clock_estimates VALUES(7,2,6,5142092988,-36999255702.699996948,32.005000000000002557,7,222077.63986975917942,0);
INSERT INTO clock_estimates VALUES(8,2,7,6542266980,-36996079892.978569029,-46.721071428571427476,11,223333.29992417266475,1);
INSERT INTO clock_estimates VALUES(9,2,8,7942060550,-36996079892.978569029,-46.721071428571427476,15,212114.06227955094073,1);
INSERT INTO clock_estimates VALUES(10,2,NULL,7947060550,-36996079892.978569029,-46.721071428571427476,15,212114.06227955094073,1);
CREATE TABLE events (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  position_id INTEGER REFERENCES positions(id),
  host_time_ns INTEGER NOT NULL,
  severity TEXT NOT NULL CHECK (severity IN ('info', 'warning', 'error')),
  kind TEXT NOT NULL,
  device TEXT NOT NULL,
  message TEXT NOT NULL,
  action TEXT NOT NULL CHECK (action IN ('none', 'retried', 'repeated', 'paused', 'ignored', 'aborted'))
);
INSERT INTO events VALUES(1,2,5,1000,'warning','timeout','sensor','sensor: no frame within 1000 ms','retried');
CREATE TABLE analysis_results (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  sequence_id INTEGER REFERENCES sequences(id),
  kind TEXT NOT NULL,
  result_json TEXT NOT NULL CHECK (json_valid(result_json)),
  created_utc TEXT NOT NULL
);
INSERT INTO analysis_results VALUES(1,1,1,'scurve','{"amplitude_px":0.01}','2026-12-16T02:59:02.500Z');
CREATE TABLE IF NOT EXISTS "sessions" (
  id INTEGER PRIMARY KEY,
  campaign_file_name TEXT NOT NULL,
  campaign_text TEXT NOT NULL,
  campaign_sha256 TEXT NOT NULL,
  bench_file_name TEXT NOT NULL,
  bench_text TEXT NOT NULL,
  bench_sha256 TEXT NOT NULL,
  software_version TEXT NOT NULL,
  turntable_idn TEXT NOT NULL,
  star_simulator_idn TEXT NOT NULL,
  sensor_model TEXT NOT NULL,
  sensor_serial TEXT NOT NULL,
  sensor_frame_rate_hz REAL NOT NULL,
  sensor_exposure_us INTEGER NOT NULL,
  operator_name TEXT NOT NULL,
  notes TEXT NOT NULL,
  started_utc TEXT NOT NULL,
  ended_utc TEXT,
  status TEXT NOT NULL
    CHECK (status IN ('running', 'completed', 'aborted', 'failed', 'paused', 'interrupted')),
  status_reason TEXT NOT NULL DEFAULT ''
);
INSERT INTO sessions VALUES(1,'small.toml',replace('# Paper section 4, item 3: the S-curve along x at the field centre. Inner frame held at 0; the\n# outer frame steps 0.0004 deg (about 0.02 px) 150 times from 0, i.e. 3 pixels along x, 20\n# centroid readings per position, every position reached from below.\n# Reference: docs/configuration.md.\n\n[campaign]\nname = "scurve-center-x"\noperator = "bench operator"\nnotes = "Wei, Xu & Zhang 2013, Fig. 16: outer frame 0.0004 deg x 150 at the centre"\n\n[star]\nmagnitude = 4.0          # Table 1\nband_nm = [560, 820]\n\n[settling]\nextra_settle_ms = 500\nwait_star_stable = true\nstar_stable_timeout_ms = 5000\ndiscard_early_exposures = true\n\n[sampling]\nsamples = 3\nrequire_single_star = true\nreject_saturated = true\nreject_flagged = true\nmax_frames_per_position = 100\nmax_attempts_per_position = 3\n\n[finish]\nlamp = "off"\n\n[[procedure]]\ntype = "scurve"\nname = "center-x"\naxis = "outer"\nstart_deg = 0.0\nstep_deg = 0.0004\ncount = 4\nhold_deg = 0.0\nsamples = 3\napproach = "positive"\novershoot_deg = 0.01\n','\n',char(10)),'ca8eb61c58a5777c8d9a2fa0eb1f5d6bedec39c557ec36a166e13952b7cdd82a','(embedded simulated bench)','','e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855','starbench 0.1.0','StarBench,TT-2AX-SIM,SIM0001,1.0.0','StarBench,SS-1-SIM,SIM0002,1.0.0','SB-SIM-1024','SIM-0001',5.0,140000,'bench operator','Wei, Xu & Zhang 2013, Fig. 16: outer frame 0.0004 deg x 150 at the centre','2026-12-16T02:59:02.419Z','2026-12-16T02:59:02.456Z','completed','');
INSERT INTO sessions VALUES(2,'small.toml',replace('# Paper section 4, item 3: the S-curve along x at the field centre. Inner frame held at 0; the\n# outer frame steps 0.0004 deg (about 0.02 px) 150 times from 0, i.e. 3 pixels along x, 20\n# centroid readings per position, every position reached from below.\n# Reference: docs/configuration.md.\n\n[campaign]\nname = "scurve-center-x"\noperator = "bench operator"\nnotes = "Wei, Xu & Zhang 2013, Fig. 16: outer frame 0.0004 deg x 150 at the centre"\n\n[star]\nmagnitude = 4.0          # Table 1\nband_nm = [560, 820]\n\n[settling]\nextra_settle_ms = 500\nwait_star_stable = true\nstar_stable_timeout_ms = 5000\ndiscard_early_exposures = true\n\n[sampling]\nsamples = 3\nrequire_single_star = true\nreject_saturated = true\nreject_flagged = true\nmax_frames_per_position = 100\nmax_attempts_per_position = 3\n\n[finish]\nlamp = "off"\n\n[[procedure]]\ntype = "scurve"\nname = "center-x"\naxis = "outer"\nstart_deg = 0.0\nstep_deg = 0.0004\ncount = 4\nhold_deg = 0.0\nsamples = 3\napproach = "positive"\novershoot_deg = 0.01\n','\n',char(10)),'ca8eb61c58a5777c8d9a2fa0eb1f5d6bedec39c557ec36a166e13952b7cdd82a','(embedded simulated bench)','','e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855','starbench 0.1.0','StarBench,TT-2AX-SIM,SIM0001,1.0.0','StarBench,SS-1-SIM,SIM0002,1.0.0','SB-SIM-1024','SIM-0001',5.0,140000,'bench operator','Wei, Xu & Zhang 2013, Fig. 16: outer frame 0.0004 deg x 150 at the centre','2026-12-16T02:59:02.643Z','2026-12-16T02:59:03.000Z','interrupted','stopped by a signal (SIGTERM)');
CREATE TABLE session_leases (
  session_id INTEGER PRIMARY KEY REFERENCES sessions(id),
  pid INTEGER NOT NULL,
  host TEXT NOT NULL,
  process_start TEXT NOT NULL,
  started_utc TEXT NOT NULL
);
CREATE TABLE analysis_runs (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  created_utc TEXT NOT NULL,
  software_version TEXT NOT NULL,
  options_json TEXT NOT NULL CHECK (json_valid(options_json)),
  result_json TEXT NOT NULL CHECK (json_valid(result_json)),
  result_schema INTEGER NOT NULL CHECK (result_schema >= 1),
  model_source TEXT NOT NULL DEFAULT ''
);
INSERT INTO analysis_runs VALUES(1,1,'2026-12-14T09:00:00.000Z','starbench 0.3.0','{"method":"optics"}','{"schema":1}',1,'');
CREATE TABLE analysis_scurve_points (
  run_id INTEGER NOT NULL REFERENCES analysis_runs(id),
  sequence_id INTEGER NOT NULL REFERENCES sequences(id),
  position_ordinal INTEGER NOT NULL,
  commanded_deg REAL NOT NULL,
  true_px REAL NOT NULL,
  true_subpixel REAL NOT NULL CHECK (true_subpixel >= 0 AND true_subpixel < 1),
  measured_px REAL NOT NULL,
  error_px REAL NOT NULL,
  fitted_px REAL NOT NULL,
  compensated_error_px REAL NOT NULL,
  compensated_given_model_error_px REAL,
  PRIMARY KEY (run_id, sequence_id, position_ordinal)
) WITHOUT ROWID;
INSERT INTO analysis_scurve_points VALUES(1,1,2,0.00080000000000000003833,511.54000000000002046,0.54000000000000003552,511.55000000000001138,0.010000000000000000208,0.0089999999999999993199,0.0010000000000000000208,NULL);
CREATE TABLE analysis_grid_points (
  run_id INTEGER NOT NULL REFERENCES analysis_runs(id),
  sequence_id INTEGER NOT NULL REFERENCES sequences(id),
  position_ordinal INTEGER NOT NULL,
  outer_deg REAL NOT NULL,
  inner_deg REAL NOT NULL,
  residual_x_px REAL NOT NULL,
  residual_y_px REAL NOT NULL,
  accuracy_x_arcsec REAL NOT NULL,
  accuracy_y_arcsec REAL NOT NULL,
  residual_after_x_px REAL,
  residual_after_y_px REAL,
  accuracy_after_x_arcsec REAL,
  accuracy_after_y_arcsec REAL,
  PRIMARY KEY (run_id, sequence_id, position_ordinal)
) WITHOUT ROWID;
CREATE INDEX raw_windows_by_position ON raw_windows(position_id);
CREATE INDEX health_frames_by_session ON health_frames(session_id, host_time_ns);
CREATE INDEX link_counters_by_session ON link_counters(session_id, host_time_ns);
CREATE INDEX clock_estimates_by_session ON clock_estimates(session_id, host_time_ns);
CREATE INDEX events_by_session ON events(session_id, host_time_ns);
CREATE INDEX analysis_results_by_session ON analysis_results(session_id);
CREATE INDEX analysis_runs_by_session ON analysis_runs(session_id);
COMMIT;
