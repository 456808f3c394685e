-- Named history queries. `relay-db query NAME` runs exactly these, so psql users get the same
-- answers. Views use security_invoker so row-level security applies to whoever asks.

-- Nearest valid laser return per second in [p_from, p_to). Ranges below 20 mm are the
-- sensor's error codes, not distances.
CREATE FUNCTION nearest_obstacle_per_second(p_robot_id integer, p_from timestamptz, p_to timestamptz)
RETURNS TABLE (second timestamptz, nearest_mm integer, step integer, angle_deg double precision,
               scans bigint)
LANGUAGE sql STABLE AS $$
    WITH points AS (
        SELECT date_trunc('second', s.host_time) AS second, r.range_mm,
               s.start_step + r.i::integer - 1 AS step,
               degrees(s.angle_min_rad + (r.i - 1) * s.angle_step_rad) AS angle_deg
        FROM laser_scans s, unnest(s.ranges_mm) WITH ORDINALITY AS r(range_mm, i)
        WHERE s.robot_id = p_robot_id AND s.host_time >= p_from AND s.host_time < p_to
          AND r.range_mm >= 20
    ), nearest AS (
        SELECT DISTINCT ON (second) second, range_mm, step, angle_deg
        FROM points ORDER BY second, range_mm, step
    ), counts AS (
        SELECT date_trunc('second', host_time) AS second, count(*) AS scans
        FROM laser_scans
        WHERE robot_id = p_robot_id AND host_time >= p_from AND host_time < p_to
        GROUP BY 1
    )
    SELECT n.second, n.range_mm, n.step, n.angle_deg, c.scans
    FROM nearest n JOIN counts c USING (second)
    ORDER BY n.second
$$;

-- The scan recorded closest to p_at (either side), found through the time index.
CREATE FUNCTION scan_closest_to(p_robot_id integer, p_at timestamptz)
RETURNS TABLE (scan_seq bigint, host_time timestamptz, sensor_time_ms integer,
               offset_ms double precision, points integer, nearest_mm integer, ranges_mm integer[])
LANGUAGE sql STABLE AS $$
    SELECT s.scan_seq, s.host_time, s.sensor_time_ms,
           extract(epoch FROM s.host_time - p_at) * 1000.0,
           cardinality(s.ranges_mm),
           (SELECT min(r) FROM unnest(s.ranges_mm) r WHERE r >= 20),
           s.ranges_mm
    FROM ((SELECT * FROM laser_scans
           WHERE robot_id = p_robot_id AND host_time <= p_at ORDER BY host_time DESC LIMIT 1)
          UNION ALL
          (SELECT * FROM laser_scans
           WHERE robot_id = p_robot_id AND host_time > p_at ORDER BY host_time LIMIT 1)) s
    ORDER BY abs(extract(epoch FROM s.host_time - p_at))
    LIMIT 1
$$;

CREATE VIEW scans_per_minute WITH (security_invoker = true) AS
    SELECT robot_id, date_trunc('minute', host_time) AS minute, count(*) AS scans,
           sum(cardinality(ranges_mm)) AS points, min(host_time) AS first_scan,
           max(host_time) AS last_scan
    FROM laser_scans
    GROUP BY robot_id, date_trunc('minute', host_time);

-- Every command with its ack: how long the robot took to see it and to execute it.
CREATE VIEW command_latency WITH (security_invoker = true) AS
    SELECT c.robot_id, c.seq, c.kind, c.mode, c.rule, c.issued_at, a.status, a.reason,
           a.received_at, a.executed_at,
           extract(epoch FROM a.received_at - c.issued_at) * 1000.0 AS receive_latency_ms,
           extract(epoch FROM a.executed_at - c.issued_at) * 1000.0 AS execute_latency_ms
    FROM commands c LEFT JOIN command_acks a USING (robot_id, seq);

GRANT SELECT ON scans_per_minute, command_latency TO relay_writer, relay_executor, relay_analyst;
