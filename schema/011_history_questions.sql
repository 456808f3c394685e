-- Questions people ask of a robot's history, answered in the schema so that psql and
-- `relay-db query` give the same rows. Every scan of a history table is bounded on its time
-- column by the function's own parameters and goes through the (robot_id, time) indexes: once
-- the tables are partitioned by time (010), the planner prunes the partitions outside the range
-- (at plan time when the SQL functions are inlined with constants, at run time otherwise).
-- Nothing here unnests laser ranges except scan_points_xy, which is about one scan.

-- Every scan in [p_from, p_to) whose nearest valid return is within p_within_mm (inclusive),
-- with where the robot thought it was: the latest odometry row at or before the scan. A pose
-- older than one second is no pose (NULL): odometry is written every feedback period while the
-- wheels report, so a longer gap means it was not running, and the bound keeps the lookup from
-- walking back through a whole history when odometry is missing. No laser mounting offset is
-- recorded, so the laser sits at the pose, and the obstacle is rotated by theta into the
-- odometry frame.
CREATE FUNCTION robot_pose_when_obstacle_within(p_robot_id integer, p_from timestamptz,
                                                p_to timestamptz, p_within_mm integer)
RETURNS TABLE (host_time timestamptz, scan_seq bigint, nearest_mm integer,
               nearest_angle_deg double precision, odometry_time timestamptz,
               odometry_age_ms double precision, x_m double precision, y_m double precision,
               theta_rad double precision, obstacle_x_m double precision,
               obstacle_y_m double precision)
LANGUAGE sql STABLE AS $$
    SELECT s.host_time, s.scan_seq, s.nearest_mm, degrees(s.nearest_angle_rad),
           o."time",
           ((extract(epoch FROM s.host_time) - extract(epoch FROM o."time")) * 1000.0)::float8,
           o.x_m, o.y_m, o.theta_rad,
           o.x_m + cos(o.theta_rad) * l.x_m - sin(o.theta_rad) * l.y_m,
           o.y_m + sin(o.theta_rad) * l.x_m + cos(o.theta_rad) * l.y_m
    FROM laser_scan_summaries s
    CROSS JOIN LATERAL (SELECT s.nearest_mm / 1000.0::float8 * cos(s.nearest_angle_rad) AS x_m,
                               s.nearest_mm / 1000.0::float8 * sin(s.nearest_angle_rad) AS y_m) l
    LEFT JOIN LATERAL (
        SELECT d."time", d.x_m, d.y_m, d.theta_rad
        FROM odometry d
        WHERE d.robot_id = p_robot_id AND d."time" <= s.host_time
          AND d."time" > s.host_time - interval '1 second'
          -- The same bounds in the function's parameters, which the planner can prune with.
          AND d."time" > p_from - interval '1 second' AND d."time" < p_to
        ORDER BY d."time" DESC
        LIMIT 1) o ON true
    WHERE s.robot_id = p_robot_id AND s.host_time >= p_from AND s.host_time < p_to
      AND s.nearest_mm <= p_within_mm
    ORDER BY s.host_time, s.scan_seq
$$;

-- commands_around looks commands up by the time they were issued, not by seq.
CREATE INDEX commands_issued_at ON commands (robot_id, issued_at);

-- What the host commanded and what the robot reported within p_window_ms either side of p_at
-- (both ends included), as one time-ordered list: commands at their issued_at with their acks
-- (NULL ack columns when none was stored), and robot_events at their time. PL/pgSQL, not SQL,
-- so that a bad window is refused before anything is read, also when the window holds no rows.
CREATE FUNCTION commands_around(p_robot_id integer, p_at timestamptz, p_window_ms integer)
RETURNS TABLE (source text, "time" timestamptz, offset_ms double precision, seq bigint,
               kind text, mode text, speed_mps double precision, vx_mps double precision,
               vy_mps double precision, wz_radps double precision, rule text,
               issued_at timestamptz, status text, reason text, received_at timestamptz,
               executed_at timestamptz, event text, detail text)
LANGUAGE plpgsql STABLE AS $$
DECLARE
    v_from timestamptz;
    v_to timestamptz;
BEGIN
    -- An hour either side is far more than any command's lease (006 bounds it at an hour); a
    -- larger window is a mistake in the units, not a question about one moment.
    IF p_window_ms IS NULL OR p_window_ms < 0 OR p_window_ms > 3600000 THEN
        RAISE EXCEPTION 'commands_around: window % ms is not in 0..3600000', p_window_ms
            USING ERRCODE = '22023';
    END IF;
    v_from := p_at - p_window_ms * interval '1 ms';
    v_to := p_at + p_window_ms * interval '1 ms';
    RETURN QUERY
        SELECT w.source, w.t,
               ((extract(epoch FROM w.t) - extract(epoch FROM p_at)) * 1000.0)::float8,
               w.seq, w.kind, w.mode, w.speed_mps, w.vx_mps, w.vy_mps, w.wz_radps, w.rule,
               w.issued_at, w.status, w.reason, w.received_at, w.executed_at, w.event, w.detail
        FROM (SELECT 'command'::text AS source, c.issued_at AS t, c.seq, c.kind, c.mode,
                     c.speed_mps, c.vx_mps, c.vy_mps, c.wz_radps, c.rule, c.issued_at,
                     a.status, a.reason, a.received_at, a.executed_at,
                     NULL::text AS event, NULL::text AS detail
              FROM commands c
              LEFT JOIN command_acks a ON a.robot_id = c.robot_id AND a.seq = c.seq
              WHERE c.robot_id = p_robot_id AND c.issued_at >= v_from AND c.issued_at <= v_to
              UNION ALL
              SELECT 'event'::text, e."time", NULL::bigint, NULL::text, NULL::text,
                     NULL::float8, NULL::float8, NULL::float8, NULL::float8, NULL::text,
                     NULL::timestamptz, NULL::text, NULL::text, NULL::timestamptz,
                     NULL::timestamptz, e.event, e.detail
              FROM robot_events e
              WHERE e.robot_id = p_robot_id AND e."time" >= v_from AND e."time" <= v_to) w
        -- At the same instant a command comes before the event it may have caused.
        ORDER BY w.t, w.source, w.seq, w.event, w.detail;
END $$;

-- Per minute of [p_from, p_to): the smallest valid nearest return, the first scan that reached
-- it (earliest host_time, then lowest scan_seq) with its step and angle, and how many scans the
-- minute holds. Minutes whose scans hold no valid return are left out, as
-- nearest_obstacle_per_second leaves out such seconds. One pass and one sort: the count's window
-- is ordered like DISTINCT ON (with a frame of the whole minute), so both share the sort, and
-- NULLS LAST puts a minute's scans without a valid return behind the others. Encoding the time
-- into an aggregate's array instead was slower (numeric epochs) and breaks on infinite times.
CREATE FUNCTION closest_approach_per_minute(p_robot_id integer, p_from timestamptz,
                                            p_to timestamptz)
RETURNS TABLE (minute timestamptz, nearest_mm integer, host_time timestamptz, scan_seq bigint,
               step integer, angle_deg double precision, scans bigint)
LANGUAGE sql STABLE AS $$
    SELECT d.minute, d.nearest_mm, d.host_time, d.scan_seq, d.nearest_step,
           degrees(d.nearest_angle_rad), d.scans
    FROM (SELECT DISTINCT ON (date_trunc('minute', s.host_time))
                 date_trunc('minute', s.host_time) AS minute, s.nearest_mm, s.host_time,
                 s.scan_seq, s.nearest_step, s.nearest_angle_rad, count(*) OVER w AS scans
          FROM laser_scan_summaries s
          WHERE s.robot_id = p_robot_id AND s.host_time >= p_from AND s.host_time < p_to
          WINDOW w AS (PARTITION BY date_trunc('minute', s.host_time)
                       ORDER BY s.nearest_mm NULLS LAST, s.host_time, s.scan_seq
                       ROWS BETWEEN UNBOUNDED PRECEDING AND UNBOUNDED FOLLOWING)
          ORDER BY date_trunc('minute', s.host_time), s.nearest_mm NULLS LAST, s.host_time,
                   s.scan_seq) d
    WHERE d.nearest_mm IS NOT NULL
    ORDER BY d.minute
$$;

-- The scan closest to p_at, found by the same two one-sided index lookups as scan_closest_to
-- (003), as one row per valid return (>= 20 mm) for plotting: x and y in the laser's frame
-- (REP-103: x forward, y left, angles counter-clockwise from x). Equally near scans before and
-- after p_at: the earlier; scans at the same host_time: the lowest scan_seq. A scan without a
-- valid return gives no rows.
CREATE FUNCTION scan_points_xy(p_robot_id integer, p_at timestamptz)
RETURNS TABLE (scan_seq bigint, host_time timestamptz, step integer, range_mm integer,
               angle_rad double precision, x_m double precision, y_m double precision)
LANGUAGE sql STABLE AS $$
    SELECT s.scan_seq, s.host_time, s.start_step + r.i::integer - 1, r.range_mm, p.angle_rad,
           r.range_mm / 1000.0::float8 * cos(p.angle_rad),
           r.range_mm / 1000.0::float8 * sin(p.angle_rad)
    FROM (SELECT n.scan_seq, n.host_time, n.start_step, n.angle_min_rad, n.angle_step_rad,
                 n.ranges_mm
          FROM ((SELECT b.scan_seq, b.host_time, b.start_step, b.angle_min_rad, b.angle_step_rad,
                        b.ranges_mm
                 FROM laser_scans b
                 WHERE b.robot_id = p_robot_id AND b.host_time <= p_at
                 ORDER BY b.host_time DESC, b.scan_seq LIMIT 1)
                UNION ALL
                (SELECT a.scan_seq, a.host_time, a.start_step, a.angle_min_rad, a.angle_step_rad,
                        a.ranges_mm
                 FROM laser_scans a
                 WHERE a.robot_id = p_robot_id AND a.host_time > p_at
                 ORDER BY a.host_time, a.scan_seq LIMIT 1)) n
          ORDER BY abs(extract(epoch FROM n.host_time) - extract(epoch FROM p_at)), n.host_time
          LIMIT 1) s
    CROSS JOIN LATERAL unnest(s.ranges_mm) WITH ORDINALITY AS r(range_mm, i)
    CROSS JOIN LATERAL (SELECT s.angle_min_rad + (r.i - 1) * s.angle_step_rad AS angle_rad) p
    WHERE r.range_mm >= 20
    ORDER BY r.i
$$;

-- Invoker rights: each caller also needs SELECT on the tables a function reads, which the
-- roles that may ask these questions already have (002, 004, 005, 006, 009).
REVOKE ALL ON FUNCTION
    robot_pose_when_obstacle_within(integer, timestamptz, timestamptz, integer),
    commands_around(integer, timestamptz, integer),
    closest_approach_per_minute(integer, timestamptz, timestamptz),
    scan_points_xy(integer, timestamptz) FROM PUBLIC;
GRANT EXECUTE ON FUNCTION
    robot_pose_when_obstacle_within(integer, timestamptz, timestamptz, integer),
    commands_around(integer, timestamptz, integer),
    closest_approach_per_minute(integer, timestamptz, timestamptz),
    scan_points_xy(integer, timestamptz) TO relay_writer, relay_analyst;
GRANT EXECUTE ON FUNCTION commands_around(integer, timestamptz, integer) TO relay_operator;
