-- scans_per_minute (003, 012) answers for a robot's whole history, which with months kept is
-- millions of rollup rows. The same counts for the scans in [p_from, p_to), read from the
-- partitions of that range only: whole seconds from the per-second rollup, the seconds the
-- window cuts from their scans. With -infinity and infinity it is the view's answer.
CREATE FUNCTION scans_per_minute_between(p_robot_id integer, p_from timestamptz,
                                         p_to timestamptz)
RETURNS TABLE (minute timestamptz, scans bigint, points bigint, first_scan timestamptz,
               last_scan timestamptz)
LANGUAGE sql STABLE AS $$
    SELECT date_trunc('minute', x.second), sum(x.scans)::bigint, sum(x.points)::bigint,
           min(x.first_scan), max(x.last_scan)
    FROM (SELECT r.second, r.scans, r.points, r.first_scan, r.last_scan
          FROM laser_scan_seconds r
          WHERE r.robot_id = p_robot_id AND r.second >= p_from AND r.second < p_to
            AND r.second + interval '1 second' <= p_to
          UNION ALL
          SELECT date_trunc('second', s.host_time), 1, s.points, s.host_time, s.host_time
          FROM laser_scans_of_cut_seconds(p_robot_id, p_from, p_to) s) x
    GROUP BY 1
    ORDER BY 1
$$;
GRANT EXECUTE ON FUNCTION scans_per_minute_between(integer, timestamptz, timestamptz)
    TO relay_writer, relay_analyst;
