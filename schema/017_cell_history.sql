-- The pick cell's history: what the overhead camera saw on the belt, how fast the belt ran, and
-- the named questions about it and about the arm's picks. Cells are keyed by cell_id (one belt
-- with its camera); part ids are the camera host's, unique within a cell. The per-observation
-- and per-estimate tables are history tables (010): partitioned by time, one DEFAULT partition,
-- dropped by relay_history_maintain with the rest.

-- Every sighting of a part: the centre of its region in the image (pixels, origin at the
-- image's top-left corner) and on the belt plane after calibration (mm, the cell's frame).
CREATE TABLE part_observations (
    cell_id  integer          NOT NULL CHECK (cell_id > 0),
    part_id  bigint           NOT NULL CHECK (part_id > 0),
    "time"   timestamptz      NOT NULL,
    x_px     double precision NOT NULL,
    y_px     double precision NOT NULL,
    x_mm     double precision NOT NULL,
    y_mm     double precision NOT NULL,
    PRIMARY KEY (cell_id, part_id, "time"),
    CONSTRAINT part_observations_time_plausible CHECK (
        isfinite("time") AND "time" > '2000-01-01 00:00+00' AND "time" < '2200-01-01 00:00+00'),
    CONSTRAINT part_observations_numbers_finite CHECK (
        relay_finite(x_px) AND relay_finite(y_px) AND relay_finite(x_mm) AND relay_finite(y_mm)),
    -- Inside some image (no camera is 65,536 pixels wide) and some cell (100 m either way).
    CONSTRAINT part_observations_in_range CHECK (
        x_px >= 0 AND x_px < 65536 AND y_px >= 0 AND y_px < 65536 AND
        abs(x_mm) <= 100000 AND abs(y_mm) <= 100000)
) PARTITION BY RANGE ("time");
CREATE INDEX part_observations_time ON part_observations (cell_id, "time");

-- The belt's speed as the camera host estimated it (from a part's successive positions, or
-- from several), along the belt; part_id NULL when it is not one part's.
CREATE TABLE belt_speed_estimates (
    cell_id     integer          NOT NULL CHECK (cell_id > 0),
    "time"      timestamptz      NOT NULL,
    speed_mm_s  double precision NOT NULL,
    part_id     bigint           CHECK (part_id IS NULL OR part_id > 0),
    PRIMARY KEY (cell_id, "time"),
    CONSTRAINT belt_speed_estimates_time_plausible CHECK (
        isfinite("time") AND "time" > '2000-01-01 00:00+00' AND "time" < '2200-01-01 00:00+00'),
    -- No pick cell's belt runs at 10 m/s.
    CONSTRAINT belt_speed_estimates_speed_finite CHECK (
        relay_finite(speed_mm_s) AND abs(speed_mm_s) <= 10000)
) PARTITION BY RANGE ("time");

CREATE TABLE public.part_observations_default PARTITION OF part_observations DEFAULT;
CREATE TABLE public.belt_speed_estimates_default PARTITION OF belt_speed_estimates DEFAULT;
INSERT INTO history_tables VALUES
    ('part_observations', 'time', 'public.part_observations_default'::regclass),
    ('belt_speed_estimates', 'time', 'public.belt_speed_estimates_default'::regclass);
DO $$
BEGIN
    FOR d IN 0..3 LOOP
        PERFORM relay_history_create_partition('part_observations', now() + d * interval '1 day');
        PERFORM relay_history_create_partition('belt_speed_estimates', now() + d * interval '1 day');
    END LOOP;
END $$;

-- One row per part: its first and last sighting and where it was then, and how often it was
-- seen. Kept by the database from the observations each statement stored (as laser_scan_seconds,
-- 012), so it cannot disagree with them whoever writes them; not partitioned (a row per part),
-- so a part's first sighting is known after retention dropped its observations.
CREATE TABLE cell_parts (
    cell_id        integer          NOT NULL,
    part_id        bigint           NOT NULL,
    first_seen_at  timestamptz      NOT NULL,
    last_seen_at   timestamptz      NOT NULL,
    observations   bigint           NOT NULL,
    first_x_mm     double precision NOT NULL,
    first_y_mm     double precision NOT NULL,
    last_x_mm      double precision NOT NULL,
    last_y_mm      double precision NOT NULL,
    PRIMARY KEY (cell_id, part_id)
);
CREATE INDEX cell_parts_first_seen ON cell_parts (cell_id, first_seen_at);

CREATE FUNCTION cell_parts_fold() RETURNS trigger
LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, public AS $$
BEGIN
    INSERT INTO cell_parts AS t
    SELECT n.cell_id, n.part_id, min(n."time"), max(n."time"), count(*),
           (array_agg(n.x_mm ORDER BY n."time"))[1], (array_agg(n.y_mm ORDER BY n."time"))[1],
           (array_agg(n.x_mm ORDER BY n."time" DESC))[1],
           (array_agg(n.y_mm ORDER BY n."time" DESC))[1]
    FROM new_observations n
    GROUP BY n.cell_id, n.part_id
    ON CONFLICT (cell_id, part_id) DO UPDATE SET
        observations = t.observations + EXCLUDED.observations,
        first_seen_at = least(t.first_seen_at, EXCLUDED.first_seen_at),
        first_x_mm = CASE WHEN EXCLUDED.first_seen_at < t.first_seen_at
                          THEN EXCLUDED.first_x_mm ELSE t.first_x_mm END,
        first_y_mm = CASE WHEN EXCLUDED.first_seen_at < t.first_seen_at
                          THEN EXCLUDED.first_y_mm ELSE t.first_y_mm END,
        last_seen_at = greatest(t.last_seen_at, EXCLUDED.last_seen_at),
        last_x_mm = CASE WHEN EXCLUDED.last_seen_at > t.last_seen_at
                         THEN EXCLUDED.last_x_mm ELSE t.last_x_mm END,
        last_y_mm = CASE WHEN EXCLUDED.last_seen_at > t.last_seen_at
                         THEN EXCLUDED.last_y_mm ELSE t.last_y_mm END;
    RETURN NULL;
END $$;
REVOKE ALL ON FUNCTION cell_parts_fold() FROM PUBLIC;

-- Once per statement with exactly the rows it stored: a retried batch (ON CONFLICT DO NOTHING)
-- is not counted twice, and rows moved out of the default partition (inserted into the
-- partition itself) are not counted again.
CREATE TRIGGER part_observations_fold AFTER INSERT ON part_observations
    REFERENCING NEW TABLE AS new_observations FOR EACH STATEMENT EXECUTE FUNCTION cell_parts_fold();

REVOKE ALL ON part_observations, belt_speed_estimates, cell_parts FROM PUBLIC;
GRANT SELECT, INSERT ON part_observations, belt_speed_estimates TO relay_writer;
GRANT SELECT ON cell_parts TO relay_writer;
GRANT SELECT ON part_observations, belt_speed_estimates, cell_parts TO relay_analyst;

-- ---------------------------------------------------------------------------------------------
-- Named questions (`relay-db query`), invoker rights: each caller needs SELECT on what it reads.

-- Per minute of [p_from, p_to) with sightings: the distinct parts seen, the parts seen for the
-- first time ever (their first sighting in that minute and in the window), and the sightings.
CREATE FUNCTION parts_seen_per_minute(p_cell_id integer, p_from timestamptz, p_to timestamptz)
RETURNS TABLE (minute timestamptz, parts_seen bigint, parts_new bigint, observations bigint)
LANGUAGE sql STABLE AS $$
    SELECT s.minute, s.parts_seen, coalesce(n.parts_new, 0)::bigint, s.observations
    FROM (SELECT date_trunc('minute', o."time") AS minute, count(DISTINCT o.part_id) AS parts_seen,
                 count(*) AS observations
          FROM part_observations o
          WHERE o.cell_id = p_cell_id AND o."time" >= p_from AND o."time" < p_to
          GROUP BY 1) s
    LEFT JOIN (SELECT date_trunc('minute', p.first_seen_at) AS minute, count(*) AS parts_new
               FROM cell_parts p
               WHERE p.cell_id = p_cell_id AND p.first_seen_at >= p_from AND p.first_seen_at < p_to
               GROUP BY 1) n USING (minute)
    ORDER BY s.minute
$$;

-- The belt's speed over [p_from, p_to) in buckets of p_bucket_s seconds aligned to the Unix
-- epoch (60: per minute): how many estimates, their mean, least and greatest. PL/pgSQL so that
-- a bad bucket is refused before anything is read.
CREATE FUNCTION belt_speed_over_time(p_cell_id integer, p_from timestamptz, p_to timestamptz,
                                     p_bucket_s integer DEFAULT 60)
RETURNS TABLE (bucket timestamptz, estimates bigint, mean_mm_s double precision,
               min_mm_s double precision, max_mm_s double precision)
LANGUAGE plpgsql STABLE AS $$
BEGIN
    IF p_bucket_s IS NULL OR p_bucket_s < 1 OR p_bucket_s > 86400 THEN
        RAISE EXCEPTION 'belt_speed_over_time: bucket % s is not in 1..86400', p_bucket_s
            USING ERRCODE = '22023';
    END IF;
    RETURN QUERY
        SELECT date_bin(p_bucket_s * interval '1 second', b."time", timestamptz '1970-01-01 00:00:00+00'),
               count(*), avg(b.speed_mm_s), min(b.speed_mm_s), max(b.speed_mm_s)
        FROM belt_speed_estimates b
        WHERE b.cell_id = p_cell_id AND b."time" >= p_from AND b."time" < p_to
        GROUP BY 1
        ORDER BY 1;
END $$;

-- Picks per arm whose pick time falls in [p_from, p_to) (p_arm_id NULL: every arm): pick
-- commands issued (gripper closed on a part), attempted (acked executed), picked and missed as
-- the arm reported (attempts whose outcome it could not tell are neither), and picked over
-- attempted (NULL when nothing was attempted). Arms without pick commands in the window give no
-- row.
CREATE FUNCTION arm_picks_between(p_arm_id integer, p_from timestamptz, p_to timestamptz)
RETURNS TABLE (arm_id integer, pick_commands bigint, attempted bigint, picked bigint,
               missed bigint, success_ratio double precision)
LANGUAGE sql STABLE AS $$
    SELECT g.arm_id, g.commands, g.attempted, g.picked, g.missed,
           CASE WHEN g.attempted > 0 THEN g.picked::float8 / g.attempted END
    FROM (SELECT c.arm_id, count(*) AS commands,
                 count(*) FILTER (WHERE a.status = 'executed') AS attempted,
                 count(*) FILTER (WHERE a.pick_outcome = 'picked') AS picked,
                 count(*) FILTER (WHERE a.pick_outcome = 'missed') AS missed
          FROM arm_commands c
          LEFT JOIN arm_command_acks a ON a.arm_id = c.arm_id AND a.seq = c.seq
          WHERE (p_arm_id IS NULL OR c.arm_id = p_arm_id)
            AND c.at_pick_time >= p_from AND c.at_pick_time < p_to
            AND c.gripper = 'closed' AND c.part_id IS NOT NULL
          GROUP BY c.arm_id) g
    ORDER BY g.arm_id
$$;

-- Every arm command with its ack: how long the arm took to see and to execute it, and how late
-- it reached the targets against at_pick_time (negative: early). command_latency's sibling (013).
CREATE VIEW arm_command_latency WITH (security_invoker = true) AS
    SELECT c.arm_id, c.seq, c.part_id, c.gripper, c.rule, c.issued_at, c.at_pick_time,
           a.status, a.reason, a.pick_outcome, a.received_at, a.executed_at,
           date_part('epoch', a.received_at - c.issued_at) * 1000.0 AS receive_latency_ms,
           date_part('epoch', a.executed_at - c.issued_at) * 1000.0 AS execute_latency_ms,
           date_part('epoch', a.executed_at - c.at_pick_time) * 1000.0 AS pick_lateness_ms
    FROM arm_commands c LEFT JOIN arm_command_acks a USING (arm_id, seq);
GRANT SELECT ON arm_command_latency TO relay_writer, relay_analyst, relay_operator, relay_arm;

REVOKE ALL ON FUNCTION
    parts_seen_per_minute(integer, timestamptz, timestamptz),
    belt_speed_over_time(integer, timestamptz, timestamptz, integer),
    arm_picks_between(integer, timestamptz, timestamptz) FROM PUBLIC;
GRANT EXECUTE ON FUNCTION
    parts_seen_per_minute(integer, timestamptz, timestamptz),
    belt_speed_over_time(integer, timestamptz, timestamptz, integer),
    arm_picks_between(integer, timestamptz, timestamptz) TO relay_writer, relay_analyst;
GRANT EXECUTE ON FUNCTION arm_picks_between(integer, timestamptz, timestamptz) TO relay_operator;
