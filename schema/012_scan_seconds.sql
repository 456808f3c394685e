-- Per-second rollup of the scan summaries, kept as scans are stored. Over an hour of one robot,
-- nearest_obstacle_per_second still aggregated 144,000 summary rows (about 110 ms here); the
-- rollup holds 3,600, and minute-level questions read it too. It is maintained by the database in
-- the inserting statement's transaction, from the rows that statement stored, so it cannot
-- disagree with the scans whoever writes them.
CREATE TABLE laser_scan_seconds (
    robot_id                 integer          NOT NULL,
    second                   timestamptz      NOT NULL,
    scans                    integer          NOT NULL,
    points                   bigint           NOT NULL,
    first_scan               timestamptz      NOT NULL,
    last_scan                timestamptz      NOT NULL,
    -- The second's nearest valid return: the smallest range, among equal ranges the lowest step,
    -- then the lowest angle (nearest_obstacle_per_second's order). NULL when no scan of the
    -- second had one.
    nearest_mm               integer,
    nearest_step             integer,
    nearest_angle_rad        double precision,
    -- The first scan of the second to come that near (earliest host time, then lowest seq:
    -- closest_approach_per_minute's order), with its step and angle.
    first_nearest_time       timestamptz,
    first_nearest_seq        bigint,
    first_nearest_step       integer,
    first_nearest_angle_rad  double precision,
    PRIMARY KEY (robot_id, second)
) PARTITION BY RANGE (second);

-- Retention treats it like the scans it rolls up: same period, dropped with them.
DO $$
BEGIN
    EXECUTE 'CREATE TABLE public.laser_scan_seconds_default PARTITION OF laser_scan_seconds DEFAULT';
    INSERT INTO history_tables VALUES ('laser_scan_seconds', 'second',
                                       'public.laser_scan_seconds_default'::regclass);
END $$;

-- The one statement that folds rows shaped like laser_scan_data, from the relation named
-- p_rows, into the rollup: the trigger runs it on a statement's new rows (a transition table is
-- visible only to the trigger function's own statements, hence a statement text, not a
-- function), this migration once on the scans already stored. p_rows is this schema's own
-- identifier, never data.
CREATE FUNCTION laser_scan_seconds_fold_sql(p_rows text) RETURNS text
LANGUAGE sql IMMUTABLE AS $fold$
    SELECT format($sql$
    INSERT INTO laser_scan_seconds AS t
    SELECT g.robot_id, g.second, g.scans, g.points, g.first_scan, g.last_scan,
           g.m[1]::integer, g.m[2]::integer, g.m[3],
           f.host_time, f.scan_seq, f.nearest_step, f.nearest_angle_rad
    FROM (SELECT n.robot_id, date_trunc('second', n.host_time) AS second,
                 count(*)::integer AS scans, sum(n.points) AS points,
                 min(n.host_time) AS first_scan, max(n.host_time) AS last_scan,
                 -- Arrays compare element by element; ranges and steps are exact in float8.
                 min(ARRAY[n.nearest_mm, n.nearest_step, n.nearest_angle_rad])
                     FILTER (WHERE n.nearest_mm IS NOT NULL) AS m
          FROM %1$I n
          WHERE isfinite(n.host_time)
          GROUP BY 1, 2) g
    LEFT JOIN (SELECT DISTINCT ON (n.robot_id, date_trunc('second', n.host_time))
                      n.robot_id, date_trunc('second', n.host_time) AS second, n.host_time,
                      n.scan_seq, n.nearest_step, n.nearest_angle_rad
               FROM %1$I n
               WHERE isfinite(n.host_time) AND n.nearest_mm IS NOT NULL
               ORDER BY n.robot_id, date_trunc('second', n.host_time), n.nearest_mm,
                        n.host_time, n.scan_seq) f USING (robot_id, second)
    ON CONFLICT (robot_id, second) DO UPDATE SET
        scans = t.scans + EXCLUDED.scans,
        points = t.points + EXCLUDED.points,
        first_scan = least(t.first_scan, EXCLUDED.first_scan),
        last_scan = greatest(t.last_scan, EXCLUDED.last_scan),
        (nearest_mm, nearest_step, nearest_angle_rad) = (
            SELECT CASE WHEN k THEN EXCLUDED.nearest_mm ELSE t.nearest_mm END,
                   CASE WHEN k THEN EXCLUDED.nearest_step ELSE t.nearest_step END,
                   CASE WHEN k THEN EXCLUDED.nearest_angle_rad ELSE t.nearest_angle_rad END
            FROM (SELECT EXCLUDED.nearest_mm IS NOT NULL AND
                         (t.nearest_mm IS NULL OR
                          (EXCLUDED.nearest_mm, EXCLUDED.nearest_step, EXCLUDED.nearest_angle_rad) <
                          (t.nearest_mm, t.nearest_step, t.nearest_angle_rad)) AS k) keep),
        (first_nearest_time, first_nearest_seq, first_nearest_step, first_nearest_angle_rad) = (
            SELECT CASE WHEN k THEN EXCLUDED.first_nearest_time ELSE t.first_nearest_time END,
                   CASE WHEN k THEN EXCLUDED.first_nearest_seq ELSE t.first_nearest_seq END,
                   CASE WHEN k THEN EXCLUDED.first_nearest_step ELSE t.first_nearest_step END,
                   CASE WHEN k THEN EXCLUDED.first_nearest_angle_rad
                        ELSE t.first_nearest_angle_rad END
            FROM (SELECT EXCLUDED.nearest_mm IS NOT NULL AND
                         (t.nearest_mm IS NULL OR
                          (EXCLUDED.nearest_mm, EXCLUDED.first_nearest_time,
                           EXCLUDED.first_nearest_seq) <
                          (t.nearest_mm, t.first_nearest_time, t.first_nearest_seq)) AS k) keep)
    $sql$, p_rows)
$fold$;
REVOKE ALL ON FUNCTION laser_scan_seconds_fold_sql(text) FROM PUBLIC;

CREATE FUNCTION laser_scan_seconds_fold() RETURNS trigger
LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, public AS $$
BEGIN
    EXECUTE laser_scan_seconds_fold_sql('new_scans');
    RETURN NULL;
END $$;
REVOKE ALL ON FUNCTION laser_scan_seconds_fold() FROM PUBLIC;

-- Once per statement, with exactly the rows it stored (ON CONFLICT DO NOTHING's skipped rows are
-- not among them), so a retried batch is not counted twice.
CREATE TRIGGER laser_scan_seconds_fold AFTER INSERT ON laser_scan_data
    REFERENCING NEW TABLE AS new_scans FOR EACH STATEMENT EXECUTE FUNCTION laser_scan_seconds_fold();

-- The scans already stored: partitions for their days, then one pass.
DO $$
DECLARE
    v_at timestamptz;
BEGIN
    FOR v_at IN SELECT p.from_time FROM history_partitions p
                WHERE p.table_name = 'laser_scan_data'::regclass LOOP
        PERFORM relay_history_create_partition('laser_scan_seconds', v_at);
    END LOOP;
    EXECUTE laser_scan_seconds_fold_sql('laser_scan_data');
END $$;

REVOKE ALL ON laser_scan_seconds FROM PUBLIC;
GRANT SELECT ON laser_scan_seconds TO relay_writer, relay_analyst;

-- The scans of [p_from, p_to) in the seconds the window cuts at either end (none when both ends
-- fall on whole seconds): what the rollup's whole seconds leave to count from the scans. Two
-- index ranges of at most a second each, so the questions built on it stay cheap.
CREATE FUNCTION laser_scans_of_cut_seconds(p_robot_id integer, p_from timestamptz,
                                           p_to timestamptz)
RETURNS SETOF laser_scan_data
LANGUAGE sql STABLE AS $$
    SELECT * FROM laser_scan_data s
    WHERE s.robot_id = p_robot_id
      AND ((s.host_time >= p_from
            AND s.host_time < least(p_to, date_trunc('second', p_from) + interval '1 second')
            AND date_trunc('second', p_from) < p_from)
           OR (s.host_time >= greatest(p_from, date_trunc('second', p_to)) AND s.host_time < p_to))
$$;

-- The same answers (009, 010), read from the rollup.
CREATE OR REPLACE FUNCTION nearest_obstacle_per_second(p_robot_id integer, p_from timestamptz,
                                                       p_to timestamptz)
RETURNS TABLE (second timestamptz, nearest_mm integer, step integer, angle_deg double precision,
               scans bigint)
LANGUAGE sql STABLE AS $$
    -- Whole seconds inside [p_from, p_to) come from the rollup; a second the window cuts (at
    -- either end) is counted from its scans in the window, as before.
    SELECT r.second, r.nearest_mm, r.nearest_step, degrees(r.nearest_angle_rad), r.scans::bigint
    FROM laser_scan_seconds r
    WHERE r.robot_id = p_robot_id AND r.second >= p_from AND r.second < p_to
      AND r.second + interval '1 second' <= p_to AND r.nearest_mm IS NOT NULL
    UNION ALL
    SELECT g.second, g.m[1]::integer, g.m[2]::integer, degrees(g.m[3]), g.scans
    FROM (SELECT date_trunc('second', s.host_time) AS second,
                 min(ARRAY[s.nearest_mm, s.nearest_step, s.nearest_angle_rad])
                     FILTER (WHERE s.nearest_mm IS NOT NULL) AS m,
                 count(*) AS scans
          FROM laser_scans_of_cut_seconds(p_robot_id, p_from, p_to) s
          GROUP BY 1) g
    WHERE g.m IS NOT NULL
    ORDER BY 1
$$;

CREATE OR REPLACE VIEW scans_per_minute WITH (security_invoker = true) AS
    SELECT robot_id, date_trunc('minute', second) AS minute, sum(scans)::bigint AS scans,
           sum(points)::bigint AS points, min(first_scan) AS first_scan,
           max(last_scan) AS last_scan
    FROM laser_scan_seconds
    GROUP BY robot_id, date_trunc('minute', second);

-- The scan closest to a moment, as 003 defined it, from the compact rows: its nearest return from
-- its summary, and only its own ranges decoded.
CREATE OR REPLACE FUNCTION scan_closest_to(p_robot_id integer, p_at timestamptz)
RETURNS TABLE (scan_seq bigint, host_time timestamptz, sensor_time_ms integer,
               offset_ms double precision, points integer, nearest_mm integer, ranges_mm integer[])
LANGUAGE sql STABLE AS $$
    SELECT s.scan_seq, s.host_time, s.sensor_time_ms,
           extract(epoch FROM s.host_time - p_at) * 1000.0, s.points, s.nearest_mm,
           laser_values_unpack(s.ranges_packed)
    FROM ((SELECT * FROM laser_scan_data d
           WHERE d.robot_id = p_robot_id AND d.host_time <= p_at ORDER BY d.host_time DESC LIMIT 1)
          UNION ALL
          (SELECT * FROM laser_scan_data d
           WHERE d.robot_id = p_robot_id AND d.host_time > p_at ORDER BY d.host_time LIMIT 1)) s
    ORDER BY abs(extract(epoch FROM s.host_time - p_at))
    LIMIT 1
$$;

-- closest_approach_per_minute (011) with the same answers, from the rollup: whole seconds from
-- it, the seconds a window cuts from their scans.
CREATE OR REPLACE FUNCTION closest_approach_per_minute(p_robot_id integer, p_from timestamptz,
                                                       p_to timestamptz)
RETURNS TABLE (minute timestamptz, nearest_mm integer, host_time timestamptz, scan_seq bigint,
               step integer, angle_deg double precision, scans bigint)
LANGUAGE sql STABLE AS $$
    SELECT d.minute, d.mm, d.at, d.seq, d.step, degrees(d.angle), d.scans
    FROM (SELECT DISTINCT ON (x.minute) x.minute, x.mm, x.at, x.seq, x.step, x.angle,
                 sum(x.scans) OVER (PARTITION BY x.minute) AS scans
          FROM (SELECT date_trunc('minute', r.second) AS minute, r.scans, r.nearest_mm AS mm,
                       r.first_nearest_time AS at, r.first_nearest_seq AS seq,
                       r.first_nearest_step AS step, r.first_nearest_angle_rad AS angle
                FROM laser_scan_seconds r
                WHERE r.robot_id = p_robot_id AND r.second >= p_from AND r.second < p_to
                  AND r.second + interval '1 second' <= p_to
                UNION ALL
                SELECT date_trunc('minute', s.host_time), 1, s.nearest_mm, s.host_time,
                       s.scan_seq, s.nearest_step, s.nearest_angle_rad
                FROM laser_scans_of_cut_seconds(p_robot_id, p_from, p_to) s) x
          ORDER BY x.minute, x.mm NULLS LAST, x.at, x.seq) d
    WHERE d.mm IS NOT NULL
    ORDER BY d.minute
$$;
