-- Sensor history that stays cheap to keep: the six history tables are range-partitioned on their
-- time column (daily by default) so that old days are dropped whole and time-bounded questions
-- read only the days they ask about, and laser scans are stored compact (delta-coded 16-bit
-- planes under lz4) with their per-scan summary in the same row. `laser_scans`,
-- `laser_scan_summaries` and `laser_points` keep their names and columns as views, so psql users
-- and the named queries see what they saw before. The migration runs in one transaction (the
-- migrator's): rows are moved and checked, and any mismatch rolls the whole step back.

-- ---------------------------------------------------------------------------------------------
-- Compact values. Tag 1: zigzag deltas split into a high-byte plane and a low-byte plane. Real
-- scans change little from step to step, so the high plane is nearly all zero and lz4 reduces it
-- to a few dozen bytes, while every value stays exact. Tag 2: raw big-endian int32, for rows a
-- 16-bit delta cannot hold. The writer packs in C++ (relay/scan_packing.hpp) to the same
-- bytes; these functions are for psql users, the views and this migration.
--
-- PL/pgSQL loops, not set-based SQL: its simple expressions run about twenty times faster here
-- than a generate_series with a window sum (0.2 ms against 4 ms to unpack a scan).
CREATE FUNCTION laser_values_pack(p_values integer[]) RETURNS bytea
LANGUAGE plpgsql IMMUTABLE STRICT PARALLEL SAFE AS $$
DECLARE
    v_hex text[] := ARRAY(SELECT lpad(to_hex(b), 2, '0') FROM generate_series(0, 255) b);
    v_n integer := coalesce(cardinality(p_values), 0);
    v_high text[] := array_fill(''::text, ARRAY[v_n]);
    v_low text[] := array_fill(''::text, ARRAY[v_n]);
    v_raw text[];
    v_previous bigint := 0;
    v_z bigint;
    v_x integer;
    v_k integer := 0;
BEGIN
    IF array_ndims(p_values) > 1 THEN
        RAISE EXCEPTION 'laser values must be a one-dimensional array' USING ERRCODE = '2202E';
    END IF;
    IF array_position(p_values, NULL) IS NOT NULL THEN
        RAISE EXCEPTION 'laser values cannot hold NULL elements' USING ERRCODE = '22004';
    END IF;
    -- FOREACH, not subscripts: an array given with other bounds ('[0:2]={...}') packs the same.
    FOREACH v_x IN ARRAY coalesce(p_values, '{}') LOOP
        v_k := v_k + 1;
        v_z := v_x::bigint - v_previous;
        v_z := CASE WHEN v_z >= 0 THEN 2 * v_z ELSE -2 * v_z - 1 END;
        IF v_z >= 65536 THEN
            v_raw := ARRAY(SELECT lpad(to_hex(x), 8, '0') FROM unnest(p_values) x);
            RETURN '\x02'::bytea || decode(array_to_string(v_raw, ''), 'hex');
        END IF;
        v_high[v_k] := v_hex[(v_z >> 8) + 1];
        v_low[v_k] := v_hex[(v_z & 255) + 1];
        v_previous := v_x;
    END LOOP;
    RETURN '\x01'::bytea || decode(array_to_string(v_high, '') || array_to_string(v_low, ''), 'hex');
END $$;

CREATE FUNCTION laser_values_unpack(p_packed bytea) RETURNS integer[]
LANGUAGE plpgsql IMMUTABLE STRICT PARALLEL SAFE AS $$
DECLARE
    -- Detoasted once here: get_byte on a compressed parameter would decompress it every call.
    v_bytes bytea := p_packed || '\x'::bytea;
    v_length integer := octet_length(p_packed);
    v_n integer;
    v_values integer[];
    v_sum bigint := 0;
    v_z integer;
    v_at integer;
BEGIN
    IF v_length >= 1 AND get_byte(v_bytes, 0) = 1 AND v_length % 2 = 1 THEN
        v_n := (v_length - 1) / 2;
        v_values := array_fill(0, ARRAY[v_n]);
        FOR i IN 1..v_n LOOP
            v_z := (get_byte(v_bytes, i) << 8) | get_byte(v_bytes, v_n + i);
            v_sum := v_sum + ((v_z >> 1) # -(v_z & 1));
            v_values[i] := v_sum;  -- a sum outside int32 is corrupt data: integer out of range
        END LOOP;
        RETURN v_values;
    ELSIF v_length >= 1 AND get_byte(v_bytes, 0) = 2 AND (v_length - 1) % 4 = 0 THEN
        v_n := (v_length - 1) / 4;
        v_values := array_fill(0, ARRAY[v_n]);
        FOR i IN 1..v_n LOOP
            v_at := 4 * i - 3;
            -- int4 shifts wrap: the top byte's bit 7 becomes the sign, as packed.
            v_values[i] := (get_byte(v_bytes, v_at) << 24) | (get_byte(v_bytes, v_at + 1) << 16)
                           | (get_byte(v_bytes, v_at + 2) << 8) | get_byte(v_bytes, v_at + 3);
        END LOOP;
        RETURN v_values;
    END IF;
    RAISE EXCEPTION 'not packed laser values (% bytes, tag %)', v_length,
        CASE WHEN v_length >= 1 THEN get_byte(v_bytes, 0) END USING ERRCODE = '22P03';
END $$;

-- A packed column is well formed for `points` values: the row checks below use it so that no
-- writer, fast path or not, can store bytes the views cannot read back.
CREATE FUNCTION laser_values_fit(p_packed bytea, p_points integer) RETURNS boolean
LANGUAGE sql IMMUTABLE PARALLEL SAFE AS $$
    SELECT octet_length(p_packed) >= 1 AND
           CASE get_byte(p_packed, 0)
               WHEN 1 THEN octet_length(p_packed) = 1 + 2 * p_points::bigint
               WHEN 2 THEN octet_length(p_packed) = 1 + 4 * p_points::bigint
               ELSE false END
$$;

-- ---------------------------------------------------------------------------------------------
-- Partition bookkeeping. Partitions are made by relay_history_create_partition (ahead of time
-- by relay_history_maintain, which `relay-db retention` runs) and recorded here; every history
-- table also has a DEFAULT partition, so a row whose day has no partition yet (a clock far off,
-- maintenance not run) is still stored, and moves into its partition when that is created.
CREATE TABLE history_settings (
    singleton         boolean  PRIMARY KEY DEFAULT true CHECK (singleton),
    -- date_bin needs a period without months; a period from an hour to a month keeps partitions
    -- between tiny and unwieldy.
    partition_period  interval NOT NULL DEFAULT interval '1 day'
        CHECK (partition_period >= interval '1 hour' AND partition_period <= interval '31 days'
               AND extract(month FROM partition_period) = 0
               AND extract(year FROM partition_period) = 0)
);
INSERT INTO history_settings DEFAULT VALUES;

CREATE TABLE history_tables (
    table_name         regclass PRIMARY KEY,
    time_column        name     NOT NULL,
    default_partition  regclass NOT NULL
);

CREATE TABLE history_partitions (
    table_name   regclass    NOT NULL REFERENCES history_tables ON DELETE CASCADE,
    partition    regclass    NOT NULL UNIQUE,
    from_time    timestamptz NOT NULL,
    to_time      timestamptz NOT NULL CHECK (to_time > from_time),
    PRIMARY KEY (table_name, from_time)
);

REVOKE ALL ON history_settings, history_tables, history_partitions FROM PUBLIC;
GRANT SELECT ON history_settings, history_tables, history_partitions TO relay_analyst;

-- The partition of p_table holding p_at, created when missing: one period long (aligned to the
-- Unix epoch in UTC, so every server agrees), clipped against partitions made earlier under
-- another period. Rows already in the default partition for that range move into it.
CREATE FUNCTION relay_history_create_partition(p_table regclass, p_at timestamptz,
                                               OUT partition regclass, OUT created boolean,
                                               OUT rows_moved bigint)
LANGUAGE plpgsql SET search_path = pg_catalog, public AS $$
DECLARE
    v_period interval := (SELECT s.partition_period FROM history_settings s);
    v_table history_tables%ROWTYPE;
    v_from timestamptz;
    v_to timestamptz;
    v_name text;
BEGIN
    SELECT * INTO v_table FROM history_tables t WHERE t.table_name = p_table;
    IF NOT FOUND THEN
        RAISE EXCEPTION '% is not a partitioned history table', p_table USING ERRCODE = '22023';
    END IF;
    IF p_at IS NULL OR NOT isfinite(p_at) THEN
        RAISE EXCEPTION 'no partition holds time %: such rows stay in %', p_at,
            v_table.default_partition USING ERRCODE = '22023';
    END IF;
    SELECT p.partition INTO partition FROM history_partitions p
    WHERE p.table_name = p_table AND p_at >= p.from_time AND p_at < p.to_time;
    IF FOUND THEN
        created := false;
        rows_moved := 0;
        RETURN;
    END IF;
    v_from := date_bin(v_period, p_at, timestamptz '1970-01-01 00:00:00+00');
    v_to := v_from + v_period;
    v_from := greatest(v_from, (SELECT max(p.to_time) FROM history_partitions p
                                WHERE p.table_name = p_table AND p.to_time <= p_at));
    v_to := least(v_to, (SELECT min(p.from_time) FROM history_partitions p
                         WHERE p.table_name = p_table AND p.from_time > p_at));
    v_name := format('%s_p%s', (SELECT c.relname FROM pg_class c WHERE c.oid = p_table),
                     to_char(v_from AT TIME ZONE 'UTC', 'YYYYMMDD_HH24MI'));

    -- A partition cannot be created over rows the default partition holds in its range.
    EXECUTE format('CREATE TEMP TABLE relay_moving_rows (LIKE %s)', p_table);
    EXECUTE format('WITH m AS (DELETE FROM %s WHERE %I >= $1 AND %I < $2 RETURNING *) '
                   'INSERT INTO relay_moving_rows SELECT * FROM m',
                   v_table.default_partition, v_table.time_column, v_table.time_column)
        USING v_from, v_to;
    GET DIAGNOSTICS rows_moved = ROW_COUNT;
    -- DDL takes no parameters: the bounds are times this function computed, quoted as literals.
    EXECUTE format('CREATE TABLE public.%I PARTITION OF %s FOR VALUES FROM (%L) TO (%L)',
                   v_name, p_table, v_from, v_to);
    partition := format('public.%I', v_name)::regclass;
    IF p_table = 'laser_scan_data'::regclass THEN
        -- Compress every scan: the default target (2 KB) would leave ranges-only rows raw.
        EXECUTE format('ALTER TABLE %s SET (toast_tuple_target = 128)', partition);
    END IF;
    -- Into the partition itself: the rows were stored once already, and an insert through the
    -- parent would run its statement triggers (the per-second rollup, 012) on them again.
    EXECUTE format('INSERT INTO %s SELECT * FROM relay_moving_rows', partition);
    DROP TABLE relay_moving_rows;
    INSERT INTO history_partitions VALUES (p_table, partition, v_from, v_to);
    created := true;
END $$;
REVOKE ALL ON FUNCTION relay_history_create_partition(regclass, timestamptz) FROM PUBLIC;

-- What `relay-db retention` runs (daily, from a timer): partitions for the next p_ahead_days,
-- partitions for rows waiting in the default partitions, and every partition wholly older than
-- p_keep_days dropped (rows in the default partitions older than that deleted). One row per
-- action; a dropped partition reports the planner's row estimate (counted only when the table
-- was never analyzed), not an exact count, which would read a whole day of history to delete it.
CREATE FUNCTION relay_history_maintain(p_keep_days integer, p_ahead_days integer DEFAULT 3)
RETURNS TABLE (table_name regclass, partition text, action text, rows bigint)
LANGUAGE plpgsql SET search_path = pg_catalog, public AS $$
DECLARE
    v_period interval := (SELECT s.partition_period FROM history_settings s);
    v_now timestamptz := now();
    v_cutoff timestamptz;
    v_table history_tables%ROWTYPE;
    v_part history_partitions%ROWTYPE;
    v_at timestamptz;
    v_made record;
    v_deleted bigint;
    v_rows bigint;
BEGIN
    IF p_keep_days IS NULL OR p_keep_days < 1 THEN
        RAISE EXCEPTION 'retention must keep at least 1 day of history (asked %)', p_keep_days
            USING ERRCODE = '22023';
    END IF;
    IF p_ahead_days IS NULL OR p_ahead_days < 0 OR p_ahead_days > 366 THEN
        RAISE EXCEPTION 'partitions are made 0 to 366 days ahead (asked %)', p_ahead_days
            USING ERRCODE = '22023';
    END IF;
    v_cutoff := v_now - p_keep_days * interval '1 day';
    FOR v_table IN SELECT * FROM history_tables ORDER BY 1 LOOP
        v_at := v_now;
        WHILE v_at < v_now + p_ahead_days * interval '1 day' + v_period LOOP
            v_made := relay_history_create_partition(v_table.table_name, v_at);
            IF v_made.created THEN
                RETURN QUERY SELECT v_table.table_name, v_made.partition::text, 'created'::text,
                                    v_made.rows_moved;
            END IF;
            v_at := v_at + v_period;
        END LOOP;
        -- Rows past the horizon (a clock far ahead) wait in the default partition rather than
        -- each making a partition of its own.
        FOR v_at IN EXECUTE format('SELECT DISTINCT date_bin($1, %I, $2) FROM %s '
                                   'WHERE %I >= $3 AND %I < $4',
                                   v_table.time_column, v_table.default_partition,
                                   v_table.time_column, v_table.time_column)
                    USING v_period, timestamptz '1970-01-01 00:00:00+00', v_cutoff,
                          v_now + p_ahead_days * interval '1 day' + v_period LOOP
            v_made := relay_history_create_partition(v_table.table_name, greatest(v_at, v_cutoff));
            RETURN QUERY SELECT v_table.table_name, v_made.partition::text,
                                CASE WHEN v_made.created THEN 'created' ELSE 'filled' END,
                                v_made.rows_moved;
        END LOOP;
        EXECUTE format('DELETE FROM %s WHERE %I < $1', v_table.default_partition,
                       v_table.time_column) USING v_cutoff;
        GET DIAGNOSTICS v_deleted = ROW_COUNT;
        IF v_deleted > 0 THEN
            RETURN QUERY SELECT v_table.table_name, v_table.default_partition::text,
                                'deleted'::text, v_deleted;
        END IF;
        FOR v_part IN SELECT * FROM history_partitions p
                      WHERE p.table_name = v_table.table_name AND p.to_time <= v_cutoff
                      ORDER BY p.from_time LOOP
            v_rows := (SELECT c.reltuples::bigint FROM pg_class c WHERE c.oid = v_part.partition);
            IF v_rows < 0 THEN
                -- Never analyzed (a small partition): counted instead.
                EXECUTE format('SELECT count(*) FROM %s', v_part.partition) INTO v_rows;
            END IF;
            RETURN QUERY SELECT v_table.table_name, v_part.partition::text, 'dropped'::text, v_rows;
            DELETE FROM history_partitions p WHERE p.partition = v_part.partition;
            EXECUTE format('DROP TABLE %s', v_part.partition);
        END LOOP;
    END LOOP;
END $$;
REVOKE ALL ON FUNCTION relay_history_maintain(integer, integer) FROM PUBLIC;

-- ---------------------------------------------------------------------------------------------
-- A table's rows moved into its partitioned successor are checked: the same row count and the
-- same sum of a value column on both sides, or the migration stops here and nothing changes.
CREATE FUNCTION pg_temp.relay_check_moved(p_old regclass, p_new regclass, p_sum text) RETURNS void
LANGUAGE plpgsql AS $$
DECLARE
    v_old_count bigint;
    v_new_count bigint;
    v_old_sum numeric;
    v_new_sum numeric;
BEGIN
    EXECUTE format('SELECT count(*), sum(%s) FROM %s', p_sum, p_old) INTO v_old_count, v_old_sum;
    EXECUTE format('SELECT count(*), sum(%s) FROM %s', p_sum, p_new) INTO v_new_count, v_new_sum;
    IF v_old_count <> v_new_count OR v_old_sum IS DISTINCT FROM v_new_sum THEN
        RAISE EXCEPTION 'moving % into % changed it: % rows (sum %) became % rows (sum %)',
            p_old, p_new, v_old_count, v_old_sum, v_new_count, v_new_sum;
    END IF;
END $$;

-- Partitions for every period the table's rows fall in, and for today and the next three days.
CREATE FUNCTION pg_temp.relay_partition_like(p_table regclass, p_old regclass) RETURNS void
LANGUAGE plpgsql AS $$
DECLARE
    v_column name := (SELECT t.time_column FROM history_tables t WHERE t.table_name = p_table);
    v_period interval := (SELECT s.partition_period FROM history_settings s);
    v_at timestamptz;
BEGIN
    FOR v_at IN EXECUTE format('SELECT DISTINCT date_bin($1, %I, $2) FROM %s WHERE isfinite(%I)',
                               v_column, p_old, v_column)
                USING v_period, timestamptz '1970-01-01 00:00:00+00' LOOP
        PERFORM relay_history_create_partition(p_table, v_at);
    END LOOP;
    FOR d IN 0..3 LOOP
        PERFORM relay_history_create_partition(p_table, now() + d * interval '1 day');
    END LOOP;
END $$;

CREATE FUNCTION pg_temp.relay_register(p_table regclass, p_column name) RETURNS void
LANGUAGE plpgsql AS $$
DECLARE
    v_default text := (SELECT c.relname FROM pg_class c WHERE c.oid = p_table) || '_default';
BEGIN
    EXECUTE format('CREATE TABLE public.%I PARTITION OF %s DEFAULT', v_default, p_table);
    IF p_table = 'laser_scan_data'::regclass THEN
        EXECUTE format('ALTER TABLE public.%I SET (toast_tuple_target = 128)', v_default);
    END IF;
    INSERT INTO history_tables VALUES (p_table, p_column, format('public.%I', v_default)::regclass);
END $$;

-- Views over the old tables are rebuilt below.
DROP VIEW host_run_scans;
DROP VIEW scans_per_minute;

-- ---------------------------------------------------------------------------------------------
-- Laser scans: one row per scan, ranges and intensities packed, the summary beside them.
ALTER TABLE laser_scans RENAME TO laser_scans_before_010;
ALTER INDEX laser_scans_pkey RENAME TO laser_scans_before_010_pkey;
ALTER INDEX laser_scans_time RENAME TO laser_scans_before_010_time;

CREATE TABLE laser_scan_data (
    robot_id            integer          NOT NULL,
    scan_seq            bigint           NOT NULL,
    host_time           timestamptz      NOT NULL,
    sensor_time_ms      integer          NOT NULL,
    start_step          integer          NOT NULL,
    end_step            integer          NOT NULL,
    angle_min_rad       double precision NOT NULL,
    angle_step_rad      double precision NOT NULL,
    points              integer          NOT NULL,
    valid_points        integer          NOT NULL,
    nearest_mm          integer,          -- NULL: no valid return in the scan
    nearest_step        integer,          -- the lowest step at that range
    nearest_angle_rad   double precision,
    ranges_packed       bytea            COMPRESSION lz4 NOT NULL,
    intensities_packed  bytea            COMPRESSION lz4,
    -- The partition key must be in every unique key. A writer's retry repeats the whole row,
    -- host_time included, so ON CONFLICT still recognizes it.
    PRIMARY KEY (robot_id, scan_seq, host_time),
    CHECK (points = end_step - start_step + 1),
    CHECK (valid_points BETWEEN 0 AND points),
    CHECK ((nearest_mm IS NULL) = (valid_points = 0)),
    CHECK (nearest_mm IS NULL OR (nearest_mm >= 20 AND nearest_step BETWEEN start_step AND end_step
                                  AND nearest_angle_rad IS NOT NULL)),
    CHECK (laser_values_fit(ranges_packed, points)),
    CHECK (intensities_packed IS NULL OR laser_values_fit(intensities_packed, points))
) PARTITION BY RANGE (host_time);
-- MAIN: compressed in the row, moved out of line only past a whole page.
ALTER TABLE laser_scan_data ALTER COLUMN ranges_packed SET STORAGE MAIN,
                            ALTER COLUMN intensities_packed SET STORAGE MAIN;
-- Time-range questions are answered from this index alone: it holds every column of
-- laser_scan_summaries.
CREATE INDEX laser_scan_data_time ON laser_scan_data (robot_id, host_time)
    INCLUDE (scan_seq, nearest_mm, nearest_step, nearest_angle_rad, points, valid_points);

SELECT pg_temp.relay_register('laser_scan_data', 'host_time');
SELECT pg_temp.relay_partition_like('laser_scan_data', 'laser_scans_before_010');

DO $$
BEGIN
    IF EXISTS (SELECT 1 FROM laser_scans_before_010
               WHERE array_position(ranges_mm, NULL) IS NOT NULL
                  OR array_position(intensities, NULL) IS NOT NULL) THEN
        RAISE EXCEPTION 'laser_scans holds ranges or intensities with NULL elements, which no '
                        'scan can have: delete or repair those rows, then migrate again';
    END IF;
END $$;

INSERT INTO laser_scan_data
SELECT s.robot_id, s.scan_seq, s.host_time, s.sensor_time_ms, s.start_step, s.end_step,
       s.angle_min_rad, s.angle_step_rad, m.*, laser_values_pack(s.ranges_mm),
       laser_values_pack(s.intensities)
FROM laser_scans_before_010 s
CROSS JOIN LATERAL laser_scan_summary(s.ranges_mm, s.start_step, s.angle_min_rad,
                                      s.angle_step_rad) m;
SELECT pg_temp.relay_check_moved('laser_scans_before_010', 'laser_scan_data', 'scan_seq');
-- And bit for bit: every scan's ranges and intensities read back as they were stored.
DO $$
DECLARE
    v_differ bigint;
BEGIN
    SELECT count(*) INTO v_differ
    FROM laser_scans_before_010 o
    LEFT JOIN laser_scan_data n USING (robot_id, scan_seq, host_time)
    WHERE n.robot_id IS NULL
       OR laser_values_unpack(n.ranges_packed) IS DISTINCT FROM o.ranges_mm
       OR laser_values_unpack(n.intensities_packed) IS DISTINCT FROM o.intensities;
    IF v_differ > 0 THEN
        RAISE EXCEPTION '% laser scans would not read back as stored', v_differ;
    END IF;
END $$;
DROP TABLE laser_scan_summaries;
DROP TABLE laser_scans_before_010;
DROP FUNCTION laser_scan_summarize();

-- The scans as they read before: ranges and intensities as integer arrays.
CREATE VIEW laser_scans WITH (security_invoker = true) AS
    SELECT robot_id, scan_seq, sensor_time_ms, host_time, start_step, end_step, angle_min_rad,
           angle_step_rad, laser_values_unpack(ranges_packed) AS ranges_mm,
           laser_values_unpack(intensities_packed) AS intensities
    FROM laser_scan_data;
ALTER VIEW laser_scans ALTER COLUMN start_step SET DEFAULT 0;
ALTER VIEW laser_scans ALTER COLUMN end_step SET DEFAULT 1080;
ALTER VIEW laser_scans ALTER COLUMN angle_min_rad SET DEFAULT -2.356194490192345;
ALTER VIEW laser_scans ALTER COLUMN angle_step_rad SET DEFAULT 0.004363323129985824;

-- Rows written as arrays (psql, scripts, older hosts) are packed and summarized here; the
-- host's writer does the same in C++ and writes laser_scan_data directly. A view has no unique
-- key for ON CONFLICT to use, so the key is kept here: a row that repeats a stored scan exactly
-- (a retry) is skipped and not counted, and another row under a stored robot and seq is refused
-- as a duplicate key, as the table before it did.
CREATE FUNCTION laser_scans_insert() RETURNS trigger
LANGUAGE plpgsql SET search_path = pg_catalog, public AS $$
DECLARE
    v_ranges bytea;
    v_intensities bytea;
    v_old laser_scan_data%ROWTYPE;
BEGIN
    IF NEW.ranges_mm IS NULL THEN
        RAISE EXCEPTION 'null value in column "ranges_mm" of laser scan % of robot %',
            NEW.scan_seq, NEW.robot_id USING ERRCODE = 'not_null_violation';
    END IF;
    IF array_position(NEW.ranges_mm, NULL) IS NOT NULL
       OR array_position(NEW.intensities, NULL) IS NOT NULL THEN
        RAISE EXCEPTION 'laser scan % of robot % has a NULL range or intensity',
            NEW.scan_seq, NEW.robot_id USING ERRCODE = 'not_null_violation';
    END IF;
    IF array_ndims(NEW.ranges_mm) > 1 OR array_ndims(NEW.intensities) > 1 THEN
        RAISE EXCEPTION 'laser scan % of robot % has multidimensional ranges',
            NEW.scan_seq, NEW.robot_id USING ERRCODE = 'check_violation';
    END IF;
    IF NEW.intensities IS NOT NULL
       AND cardinality(NEW.intensities) <> cardinality(NEW.ranges_mm) THEN
        RAISE EXCEPTION 'laser scan % of robot % has % intensities for % ranges', NEW.scan_seq,
            NEW.robot_id, cardinality(NEW.intensities), cardinality(NEW.ranges_mm)
            USING ERRCODE = 'check_violation';
    END IF;
    v_ranges := laser_values_pack(NEW.ranges_mm);
    v_intensities := laser_values_pack(NEW.intensities);
    -- Serializes writers of one robot's scans through the view, so the check and the insert
    -- agree. One lock per robot, not per scan: a statement of many rows must not fill the lock
    -- table.
    PERFORM pg_advisory_xact_lock(hashtext('relay.laser_scans'), NEW.robot_id);
    SELECT * INTO v_old FROM laser_scan_data d
    WHERE d.robot_id = NEW.robot_id AND d.scan_seq = NEW.scan_seq LIMIT 1;
    IF FOUND THEN
        IF (v_old.host_time, v_old.sensor_time_ms, v_old.start_step, v_old.end_step,
            v_old.angle_min_rad, v_old.angle_step_rad, v_old.ranges_packed)
           IS NOT DISTINCT FROM
           (NEW.host_time, NEW.sensor_time_ms, NEW.start_step, NEW.end_step, NEW.angle_min_rad,
            NEW.angle_step_rad, v_ranges)
           AND v_old.intensities_packed IS NOT DISTINCT FROM v_intensities THEN
            RETURN NULL;
        END IF;
        RAISE EXCEPTION 'laser scan % of robot % is already stored with other values',
            NEW.scan_seq, NEW.robot_id USING ERRCODE = 'unique_violation';
    END IF;
    INSERT INTO laser_scan_data
    SELECT NEW.robot_id, NEW.scan_seq, NEW.host_time, NEW.sensor_time_ms, NEW.start_step,
           NEW.end_step, NEW.angle_min_rad, NEW.angle_step_rad, m.*, v_ranges, v_intensities
    FROM laser_scan_summary(NEW.ranges_mm, NEW.start_step, NEW.angle_min_rad,
                            NEW.angle_step_rad) m;
    RETURN NEW;
END $$;
CREATE TRIGGER laser_scans_insert INSTEAD OF INSERT ON laser_scans
    FOR EACH ROW EXECUTE FUNCTION laser_scans_insert();

CREATE VIEW laser_scan_summaries WITH (security_invoker = true) AS
    SELECT robot_id, scan_seq, host_time, points, valid_points, nearest_mm, nearest_step,
           nearest_angle_rad
    FROM laser_scan_data;

-- ---------------------------------------------------------------------------------------------
-- The paper's per-point rows, keyed on the time of the scan they belong to.
ALTER TABLE laser_points RENAME TO laser_points_before_010;
ALTER INDEX laser_points_pkey RENAME TO laser_points_before_010_pkey;
CREATE TABLE laser_point_data (
    robot_id    integer     NOT NULL,
    scan_seq    bigint      NOT NULL,
    step        integer     NOT NULL,
    data        integer     NOT NULL,      -- range in mm
    "timestamp" integer     NOT NULL,      -- sensor timestamp in ms (24-bit, wraps)
    "time"      varchar(50) NOT NULL,      -- host time as text, as in the paper
    host_time   timestamptz NOT NULL,      -- the scan's host time: the partition key
    PRIMARY KEY (robot_id, scan_seq, step, host_time)
) PARTITION BY RANGE (host_time);
CREATE INDEX laser_point_data_time ON laser_point_data (robot_id, host_time);
SELECT pg_temp.relay_register('laser_point_data', 'host_time');

-- Old rows take their scan's time; without a stored scan, the paper's time text when it reads
-- as one, else the time of this migration (kept, never guessed away).
CREATE FUNCTION pg_temp.relay_point_time(p_robot_id integer, p_scan_seq bigint, p_time text)
RETURNS timestamptz LANGUAGE plpgsql AS $$
DECLARE
    v_at timestamptz;
BEGIN
    SELECT s.host_time INTO v_at FROM laser_scan_data s
    WHERE s.robot_id = p_robot_id AND s.scan_seq = p_scan_seq LIMIT 1;
    IF FOUND THEN
        RETURN v_at;
    END IF;
    BEGIN
        RETURN p_time::timestamptz;
    EXCEPTION WHEN others THEN
        -- Any text the paper's column may hold; the row is kept with the migration's time.
        RETURN now();
    END;
END $$;
CREATE TEMP TABLE relay_point_times AS
    SELECT robot_id, scan_seq, "time", pg_temp.relay_point_time(robot_id, scan_seq, "time") AS host_time
    FROM (SELECT DISTINCT robot_id, scan_seq, "time" FROM laser_points_before_010) p;
DO $$
DECLARE
    v_at timestamptz;
BEGIN
    FOR v_at IN SELECT DISTINCT date_bin(s.partition_period, t.host_time,
                                         timestamptz '1970-01-01 00:00:00+00')
                FROM relay_point_times t, history_settings s WHERE isfinite(t.host_time) LOOP
        PERFORM relay_history_create_partition('laser_point_data', v_at);
    END LOOP;
    FOR d IN 0..3 LOOP
        PERFORM relay_history_create_partition('laser_point_data', now() + d * interval '1 day');
    END LOOP;
END $$;
INSERT INTO laser_point_data
SELECT p.robot_id, p.scan_seq, p.step, p.data, p."timestamp", p."time", t.host_time
FROM laser_points_before_010 p JOIN relay_point_times t USING (robot_id, scan_seq, "time");
SELECT pg_temp.relay_check_moved('laser_points_before_010', 'laser_point_data', 'data');
DROP TABLE relay_point_times;
DROP TABLE laser_points_before_010;

CREATE VIEW laser_points WITH (security_invoker = true) AS
    SELECT robot_id, scan_seq, step, data, "timestamp", "time", host_time FROM laser_point_data;

-- Rows written one by one as in the paper take the scan's host time when the scan is stored,
-- else the time text when it reads as a time, else the time they arrive. The host's bulk path
-- writes laser_point_data with the scan's time directly. As for laser_scans, an exact repeat is
-- skipped and another row under a stored robot, seq and step is a duplicate key.
CREATE FUNCTION laser_points_insert() RETURNS trigger
LANGUAGE plpgsql SET search_path = pg_catalog, public AS $$
DECLARE
    v_at timestamptz := NEW.host_time;
    v_old laser_point_data%ROWTYPE;
BEGIN
    PERFORM pg_advisory_xact_lock(hashtext('relay.laser_points'), NEW.robot_id);
    SELECT * INTO v_old FROM laser_point_data p
    WHERE p.robot_id = NEW.robot_id AND p.scan_seq = NEW.scan_seq AND p.step = NEW.step LIMIT 1;
    IF FOUND THEN
        IF (v_old.data, v_old."timestamp", v_old."time") IS NOT DISTINCT FROM
           (NEW.data, NEW."timestamp", NEW."time")
           AND (NEW.host_time IS NULL OR NEW.host_time = v_old.host_time) THEN
            RETURN NULL;
        END IF;
        RAISE EXCEPTION 'laser point % of scan % of robot % is already stored with other values',
            NEW.step, NEW.scan_seq, NEW.robot_id USING ERRCODE = 'unique_violation';
    END IF;
    IF v_at IS NULL THEN
        SELECT s.host_time INTO v_at FROM laser_scan_data s
        WHERE s.robot_id = NEW.robot_id AND s.scan_seq = NEW.scan_seq LIMIT 1;
    END IF;
    IF v_at IS NULL AND NEW."time" ~ '^\d{4}-\d\d-\d\d[ T]\d\d:\d\d' THEN
        BEGIN
            v_at := NEW."time"::timestamptz;
        EXCEPTION WHEN invalid_datetime_format OR datetime_field_overflow THEN
            v_at := NULL;  -- looked like a time and was not: stored with the time it arrived
        END;
    END IF;
    NEW.host_time := coalesce(v_at, clock_timestamp());
    INSERT INTO laser_point_data VALUES (NEW.robot_id, NEW.scan_seq, NEW.step, NEW.data,
                                         NEW."timestamp", NEW."time", NEW.host_time);
    RETURN NEW;
END $$;
CREATE TRIGGER laser_points_insert INSTEAD OF INSERT ON laser_points
    FOR EACH ROW EXECUTE FUNCTION laser_points_insert();

-- ---------------------------------------------------------------------------------------------
-- Perception results per camera frame.
ALTER TABLE detections RENAME TO detections_before_010;
ALTER INDEX detections_pkey RENAME TO detections_before_010_pkey;
ALTER INDEX detections_time RENAME TO detections_before_010_time;
CREATE TABLE detections (
    robot_id   integer     NOT NULL,
    frame_seq  bigint      NOT NULL,
    kind       text        NOT NULL CHECK (kind IN ('target', 'moving', 'obstacle', 'grasp')),
    idx        integer     NOT NULL DEFAULT 0,
    "time"     timestamptz NOT NULL,
    box_x      integer,
    box_y      integer,
    box_w      integer,
    box_h      integer,
    corners    double precision[],   -- x0,y0,...,x3,y3 in image pixels
    score      double precision,
    inliers    integer,
    PRIMARY KEY (robot_id, frame_seq, kind, idx, "time")
) PARTITION BY RANGE ("time");
CREATE INDEX detections_time ON detections (robot_id, "time");
SELECT pg_temp.relay_register('detections', 'time');
SELECT pg_temp.relay_partition_like('detections', 'detections_before_010');
INSERT INTO detections SELECT * FROM detections_before_010;
SELECT pg_temp.relay_check_moved('detections_before_010', 'detections', 'frame_seq');
DROP TABLE detections_before_010;

-- What the drives report back.
ALTER TABLE motor_feedback RENAME TO motor_feedback_before_010;
ALTER INDEX motor_feedback_pkey RENAME TO motor_feedback_before_010_pkey;
CREATE TABLE motor_feedback (
    robot_id        integer     NOT NULL,
    "time"          timestamptz NOT NULL,
    wheel           smallint    NOT NULL CHECK (wheel BETWEEN 1 AND 4),
    velocity_rpm    double precision NOT NULL,
    target_rpm      double precision,
    statusword      integer,
    fault_code      integer,
    fault_text      text,
    PRIMARY KEY (robot_id, "time", wheel)
) PARTITION BY RANGE ("time");
SELECT pg_temp.relay_register('motor_feedback', 'time');
SELECT pg_temp.relay_partition_like('motor_feedback', 'motor_feedback_before_010');
INSERT INTO motor_feedback SELECT * FROM motor_feedback_before_010;
SELECT pg_temp.relay_check_moved('motor_feedback_before_010', 'motor_feedback', 'wheel');
DROP TABLE motor_feedback_before_010;

-- Dead reckoning from the wheels (004).
ALTER TABLE odometry RENAME TO odometry_before_010;
ALTER INDEX odometry_pkey RENAME TO odometry_before_010_pkey;
CREATE TABLE odometry (
    robot_id   integer          NOT NULL,
    "time"     timestamptz      NOT NULL,
    x_m        double precision NOT NULL,
    y_m        double precision NOT NULL,
    theta_rad  double precision NOT NULL,
    vx_mps     double precision NOT NULL,
    vy_mps     double precision NOT NULL,
    wz_radps   double precision NOT NULL,
    PRIMARY KEY (robot_id, "time")
) PARTITION BY RANGE ("time");
SELECT pg_temp.relay_register('odometry', 'time');
SELECT pg_temp.relay_partition_like('odometry', 'odometry_before_010');
INSERT INTO odometry SELECT * FROM odometry_before_010;
SELECT pg_temp.relay_check_moved('odometry_before_010', 'odometry', 'x_m::numeric');
DROP TABLE odometry_before_010;

-- Why the robot did what it did (005).
ALTER TABLE robot_events RENAME TO robot_events_before_010;
ALTER INDEX robot_events_pkey RENAME TO robot_events_before_010_pkey;
CREATE TABLE robot_events (
    robot_id  integer     NOT NULL,
    "time"    timestamptz NOT NULL,
    event     text        NOT NULL CHECK (event IN ('started', 'stopped', 'lease_expired',
                                                    'database_lost', 'database_back',
                                                    'drive_fault', 'fault_reset')),
    detail    text        NOT NULL DEFAULT '',
    PRIMARY KEY (robot_id, "time", event, detail)
) PARTITION BY RANGE ("time");
SELECT pg_temp.relay_register('robot_events', 'time');
SELECT pg_temp.relay_partition_like('robot_events', 'robot_events_before_010');
INSERT INTO robot_events SELECT * FROM robot_events_before_010;
SELECT pg_temp.relay_check_moved('robot_events_before_010', 'robot_events', 'length(detail)');
DROP TABLE robot_events_before_010;

-- ---------------------------------------------------------------------------------------------
-- Privileges and row security as before (002, 004, 005, 006). Partitions get no grants: every
-- login reaches rows through the partitioned table, where the policies are.
REVOKE ALL ON laser_scan_data, laser_point_data, detections, motor_feedback, odometry,
    robot_events, laser_scans, laser_points, laser_scan_summaries FROM PUBLIC;

GRANT SELECT, INSERT ON laser_scan_data, laser_point_data, laser_scans, laser_points, detections
    TO relay_writer;
GRANT SELECT ON laser_scan_summaries, motor_feedback, odometry, robot_events TO relay_writer;
GRANT SELECT, INSERT ON motor_feedback, odometry, robot_events TO relay_executor;
GRANT SELECT ON laser_scan_data, laser_point_data, laser_scans, laser_points, laser_scan_summaries,
    detections, motor_feedback, odometry, robot_events TO relay_analyst;
GRANT SELECT ON robot_events, motor_feedback TO relay_operator;

ALTER TABLE motor_feedback ENABLE ROW LEVEL SECURITY;
CREATE POLICY feedback_own_robot ON motor_feedback TO relay_executor
    USING (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user))
    WITH CHECK (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user));
CREATE POLICY feedback_all ON motor_feedback TO relay_writer, relay_analyst USING (true);
CREATE POLICY feedback_operator ON motor_feedback TO relay_operator USING (true);

ALTER TABLE odometry ENABLE ROW LEVEL SECURITY;
CREATE POLICY odometry_own_robot ON odometry TO relay_executor
    USING (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user))
    WITH CHECK (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user));
CREATE POLICY odometry_all ON odometry TO relay_writer, relay_analyst USING (true);

ALTER TABLE robot_events ENABLE ROW LEVEL SECURITY;
CREATE POLICY events_own_robot ON robot_events TO relay_executor
    USING (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user))
    WITH CHECK (robot_id IN (SELECT robot_id FROM robot_logins WHERE role_name = current_user));
CREATE POLICY events_all ON robot_events TO relay_writer, relay_analyst USING (true);
CREATE POLICY events_operator ON robot_events TO relay_operator USING (true);

-- ---------------------------------------------------------------------------------------------
-- The views over the old tables, as 006 and 009 defined them, now over the new ones.
CREATE VIEW scans_per_minute WITH (security_invoker = true) AS
    SELECT robot_id, date_trunc('minute', host_time) AS minute, count(*) AS scans,
           sum(points) AS points, min(host_time) AS first_scan, max(host_time) AS last_scan
    FROM laser_scan_data
    GROUP BY robot_id, date_trunc('minute', host_time);
GRANT SELECT ON scans_per_minute TO relay_writer, relay_executor, relay_analyst;

CREATE VIEW host_run_scans WITH (security_invoker = true) AS
    SELECT h.robot_id, h.run_id, h.started_at, h.stopped_at, h.stopped_at IS NOT NULL AS clean,
           h.first_scan_seq, h.scans_assigned_upto,
           h.scans_assigned_upto - h.first_scan_seq + 1 AS scans_assigned,
           s.stored AS scans_stored,
           h.scans_assigned_upto - h.first_scan_seq + 1 - s.stored AS scans_missing,
           h.scans_written, h.scans_dropped
    FROM host_runs h
    CROSS JOIN LATERAL (SELECT count(*) AS stored FROM laser_scan_data l
                        WHERE l.robot_id = h.robot_id AND l.scan_seq BETWEEN h.first_scan_seq
                              AND h.scans_assigned_upto) s;
GRANT SELECT ON host_run_scans TO relay_writer, relay_analyst, relay_operator;

-- Reads the summaries straight from the scans' own rows.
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
          FROM laser_scan_data s
          WHERE s.robot_id = p_robot_id AND s.host_time >= p_from AND s.host_time < p_to
          GROUP BY 1) g
    WHERE g.m IS NOT NULL
    ORDER BY g.second
$$;
