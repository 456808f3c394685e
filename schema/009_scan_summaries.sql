-- One small row per laser scan, computed when the scan is stored: the nearest valid return
-- (>= 20 mm; below are the sensor's error codes) with its step and angle, and how many of its
-- ranges are valid. Per-second and per-minute history questions read these instead of
-- unnesting 1081 ranges of every scan (nearest_obstacle_per_second over an hour went from
-- minutes to milliseconds).
CREATE TABLE laser_scan_summaries (
    robot_id          integer     NOT NULL,
    scan_seq          bigint      NOT NULL,
    host_time         timestamptz NOT NULL,
    points            integer     NOT NULL,
    valid_points      integer     NOT NULL,
    nearest_mm        integer,               -- NULL: no valid return in the scan
    nearest_step      integer,               -- the lowest step at that range
    nearest_angle_rad double precision,
    PRIMARY KEY (robot_id, scan_seq)
);
-- Time-range reads answered from the index alone.
CREATE INDEX laser_scan_summaries_time ON laser_scan_summaries (robot_id, host_time)
    INCLUDE (nearest_mm, nearest_step, nearest_angle_rad, points, valid_points);

-- The summary of one scan, by the rule the full unnest applies: the smallest valid range, and
-- among equal ranges the lowest step.
CREATE FUNCTION laser_scan_summary(p_ranges_mm integer[], p_start_step integer,
                                   p_angle_min_rad double precision,
                                   p_angle_step_rad double precision,
                                   OUT points integer, OUT valid_points integer,
                                   OUT nearest_mm integer, OUT nearest_step integer,
                                   OUT nearest_angle_rad double precision)
LANGUAGE sql IMMUTABLE PARALLEL SAFE AS $$
    SELECT cardinality(p_ranges_mm),
           (SELECT count(*) FROM unnest(p_ranges_mm) r WHERE r >= 20)::integer,
           n.range_mm, p_start_step + n.i::integer - 1,
           p_angle_min_rad + (n.i - 1) * p_angle_step_rad
    FROM (SELECT 1) one
    LEFT JOIN LATERAL (SELECT r AS range_mm, i FROM unnest(p_ranges_mm) WITH ORDINALITY AS u(r, i)
                       WHERE r >= 20 ORDER BY r, i LIMIT 1) n ON true
$$;

CREATE FUNCTION laser_scan_summarize() RETURNS trigger
LANGUAGE plpgsql SECURITY DEFINER SET search_path = public, pg_temp AS $$
BEGIN
    -- LATERAL, not (f(...)).*, which would call the function once per column.
    INSERT INTO laser_scan_summaries
    SELECT s.robot_id, s.scan_seq, s.host_time, m.*
    FROM new_scans s
    CROSS JOIN LATERAL laser_scan_summary(s.ranges_mm, s.start_step, s.angle_min_rad,
                                          s.angle_step_rad) m
    ON CONFLICT DO NOTHING;
    RETURN NULL;
END
$$;
REVOKE ALL ON FUNCTION laser_scan_summarize() FROM PUBLIC;

-- Once per statement with every row it inserted: a COPY batch moved from staging is one
-- set-based pass, and rows ON CONFLICT DO NOTHING skipped are not in the transition table.
CREATE TRIGGER laser_scans_summarize AFTER INSERT ON laser_scans
    REFERENCING NEW TABLE AS new_scans FOR EACH STATEMENT EXECUTE FUNCTION laser_scan_summarize();

-- The scans already stored.
INSERT INTO laser_scan_summaries
SELECT s.robot_id, s.scan_seq, s.host_time, m.*
FROM laser_scans s
CROSS JOIN LATERAL laser_scan_summary(s.ranges_mm, s.start_step, s.angle_min_rad,
                                      s.angle_step_rad) m;

GRANT SELECT ON laser_scan_summaries TO relay_writer, relay_analyst;

-- The same answers as before (003), from the summaries: per second the smallest range, among
-- equal ranges the lowest step (and among scans with both equal, the lowest angle); seconds whose
-- scans hold no valid return are left out. One aggregate pass: arrays compare element by
-- element, and ranges and steps are exact in float8.
CREATE OR REPLACE FUNCTION nearest_obstacle_per_second(p_robot_id integer, p_from timestamptz,
                                                       p_to timestamptz)
RETURNS TABLE (second timestamptz, nearest_mm integer, step integer, angle_deg double precision,
               scans bigint)
LANGUAGE sql STABLE AS $$
    SELECT g.second, g.m[1]::integer, g.m[2]::integer, degrees(g.m[3]), g.scans
    FROM (SELECT date_trunc('second', s.host_time) AS second,
                 min(ARRAY[s.nearest_mm, s.nearest_step, s.nearest_angle_rad])
                     FILTER (WHERE s.nearest_mm IS NOT NULL) AS m,
                 count(*) AS scans
          FROM laser_scan_summaries s
          WHERE s.robot_id = p_robot_id AND s.host_time >= p_from AND s.host_time < p_to
          GROUP BY 1) g
    WHERE g.m IS NOT NULL
    ORDER BY g.second
$$;

CREATE OR REPLACE VIEW scans_per_minute WITH (security_invoker = true) AS
    SELECT robot_id, date_trunc('minute', host_time) AS minute, count(*) AS scans,
           sum(points) AS points, min(host_time) AS first_scan, max(host_time) AS last_scan
    FROM laser_scan_summaries
    GROUP BY robot_id, date_trunc('minute', host_time);
