-- Commands that no writer, row or interleaving can turn against the robot.
--
-- * The database assigns command seqs under a per-robot row lock held until commit, so commit
--   order can never contradict seq order: a robot that has read seq N has already been able to
--   read every command below N. Writers no longer insert into commands themselves.
-- * Every command may carry an Ed25519 signature (key_id, signature) over all its fields, made by
--   the host; the robot verifies it and the database only stores it.
-- * CHECK constraints refuse infinite or reversed times, unbounded lifetimes, non-finite speeds
--   and oversized text. They are NOT VALID so that a database holding such rows from before still
--   migrates; they hold for every new row. The robot validates everything again itself.
-- * Acks get the time the database stored them, and acks timed far from its clock are refused.
-- * Host runs are recorded, so scans a killed host never stored are a visible gap.
-- * Logins are provisioned with connection limits and, for analysts, statement timeouts.

-- Operators stop robots and clear drive faults; they cannot move a robot.
DO $$
BEGIN
    IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = 'relay_operator') THEN
        BEGIN
            CREATE ROLE relay_operator NOLOGIN;
        EXCEPTION WHEN duplicate_object OR unique_violation THEN
            NULL;  -- created concurrently by the migration of another database
        END;
    END IF;
END $$;

ALTER TABLE commands
    ADD COLUMN key_id     text,
    ADD COLUMN signature  bytea,
    ADD COLUMN host_run   bigint,
    ADD COLUMN host_ref   bigint,
    ADD COLUMN issued_by  name        NOT NULL DEFAULT session_user,
    ADD COLUMN stored_at  timestamptz NOT NULL DEFAULT clock_timestamp();

-- float8 has no "finite" test; in PostgreSQL's ordering NaN sorts above 'Infinity', so this
-- excludes NaN and both infinities.
CREATE FUNCTION relay_finite(v double precision) RETURNS boolean
LANGUAGE sql IMMUTABLE PARALLEL SAFE AS $$
    SELECT v > '-Infinity'::float8 AND v < 'Infinity'::float8
$$;

ALTER TABLE commands
    ADD CONSTRAINT commands_times_finite CHECK (isfinite(issued_at) AND isfinite(expires_at)) NOT VALID,
    ADD CONSTRAINT commands_lease_positive CHECK (expires_at > issued_at) NOT VALID,
    -- Epochs, not a timestamp difference: the server's interval arithmetic wraps on extreme times.
    ADD CONSTRAINT commands_lease_bounded CHECK (
        extract(epoch FROM expires_at) - extract(epoch FROM issued_at) <= 3600) NOT VALID,
    ADD CONSTRAINT commands_times_plausible CHECK (
        issued_at > '2000-01-01 00:00+00' AND issued_at < '2200-01-01 00:00+00') NOT VALID,
    ADD CONSTRAINT commands_numbers_finite CHECK (
        (speed_mps IS NULL OR relay_finite(speed_mps)) AND (vx_mps IS NULL OR relay_finite(vx_mps)) AND
        (vy_mps IS NULL OR relay_finite(vy_mps)) AND (wz_radps IS NULL OR relay_finite(wz_radps))) NOT VALID,
    ADD CONSTRAINT commands_text_bounded CHECK (
        octet_length(kind) <= 32 AND coalesce(octet_length(mode), 0) <= 32 AND
        coalesce(octet_length(rule), 0) <= 200 AND coalesce(octet_length(key_id), 0) <= 64) NOT VALID,
    ADD CONSTRAINT commands_signature_shape CHECK (
        (key_id IS NULL AND signature IS NULL) OR
        (key_id IS NOT NULL AND octet_length(signature) = 64)) NOT VALID;

CREATE UNIQUE INDEX commands_host_ref ON commands (robot_id, host_run, host_ref)
    WHERE host_run IS NOT NULL;

-- The last seq handed out per robot. Its row is the per-robot lock: reserving updates it, and
-- the lock is held until the reserving transaction ends.
CREATE TABLE command_sequences (
    robot_id  integer PRIMARY KEY,
    last_seq  bigint  NOT NULL CHECK (last_seq >= 0)
);
INSERT INTO command_sequences (robot_id, last_seq)
    SELECT robot_id, max(seq) FROM commands GROUP BY robot_id;
REVOKE ALL ON command_sequences FROM PUBLIC;
GRANT SELECT ON command_sequences TO relay_writer, relay_analyst, relay_operator;

-- Reserves p_count consecutive seqs for robot p_robot_id and returns the first. The robot's
-- sequence row stays locked until this transaction commits or rolls back, so no other writer can
-- commit a command for the robot in between: commands commit in seq order.
CREATE FUNCTION reserve_command_seq(p_robot_id integer, p_count integer DEFAULT 1)
RETURNS bigint LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, public AS $$
DECLARE
    v_last bigint;
BEGIN
    IF p_robot_id IS NULL OR p_count IS NULL OR p_count < 1 OR p_count > 100000 THEN
        RAISE EXCEPTION 'reserve_command_seq: robot % count % is not a robot and a count in 1..100000',
            p_robot_id, p_count USING ERRCODE = 'invalid_parameter_value';
    END IF;
    INSERT INTO command_sequences AS s (robot_id, last_seq)
        VALUES (p_robot_id, coalesce((SELECT max(seq) FROM commands WHERE robot_id = p_robot_id), 0) + p_count)
        ON CONFLICT (robot_id) DO UPDATE SET last_seq = s.last_seq + p_count
        RETURNING last_seq INTO v_last;
    RETURN v_last - p_count + 1;
END $$;

-- Stores one command at a seq reserved in this transaction (or, when p_seq is NULL, at the next
-- seq, reserved here). Returns the seq. A row carrying (p_host_run, p_host_ref) that is already
-- stored is not stored again: its seq is returned, so a writer retrying after a lost commit reply
-- stores nothing twice. Operators (members of relay_operator but not relay_writer) may issue only
-- stop and fault_reset.
CREATE FUNCTION issue_command(
    p_robot_id integer, p_seq bigint, p_issued_at timestamptz, p_expires_at timestamptz,
    p_kind text, p_mode text, p_speed_mps double precision, p_vx_mps double precision,
    p_vy_mps double precision, p_wz_radps double precision, p_rule text, p_key_id text,
    p_signature bytea, p_host_run bigint DEFAULT NULL, p_host_ref bigint DEFAULT NULL)
RETURNS bigint LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, public AS $$
DECLARE
    v_last bigint;
    v_existing bigint;
    v_seq bigint := p_seq;
BEGIN
    IF NOT pg_has_role(session_user, 'relay_writer', 'MEMBER')
       AND NOT (p_kind = 'fault_reset' OR (p_kind = 'mode' AND p_mode = 'stop')) THEN
        RAISE EXCEPTION 'issue_command: % may issue only stop and fault_reset', session_user
            USING ERRCODE = 'insufficient_privilege';
    END IF;
    IF p_host_run IS NOT NULL THEN
        SELECT seq INTO v_existing FROM commands
            WHERE robot_id = p_robot_id AND host_run = p_host_run AND host_ref = p_host_ref;
        IF FOUND THEN
            RETURN v_existing;
        END IF;
    END IF;
    IF v_seq IS NULL THEN
        v_seq := reserve_command_seq(p_robot_id);
    END IF;
    -- Taking the lock here (a no-op when this transaction reserved) makes a seq that was
    -- reserved by another transaction wait for it; the trigger then refuses anything not above
    -- the stored seqs.
    SELECT last_seq INTO v_last FROM command_sequences WHERE robot_id = p_robot_id FOR UPDATE;
    IF v_last IS NULL OR v_seq > v_last THEN
        RAISE EXCEPTION 'command seq % for robot % was not reserved (reserve_command_seq)',
            v_seq, p_robot_id USING ERRCODE = 'invalid_parameter_value';
    END IF;
    INSERT INTO commands (robot_id, seq, issued_at, expires_at, kind, mode, speed_mps, vx_mps,
                          vy_mps, wz_radps, rule, key_id, signature, host_run, host_ref)
        VALUES (p_robot_id, v_seq, p_issued_at, p_expires_at, p_kind, p_mode, p_speed_mps,
                p_vx_mps, p_vy_mps, p_wz_radps, p_rule, p_key_id, p_signature, p_host_run,
                p_host_ref);
    RETURN v_seq;
END $$;

-- For psql users: an unsigned stop or fault_reset at the next seq, valid for p_lifetime_ms.
-- A robot requiring signatures executes it only if its configuration allows unsigned stops;
-- `relay-db command` issues signed ones.
CREATE FUNCTION operator_command(p_robot_id integer, p_kind text, p_lifetime_ms integer DEFAULT 2000)
RETURNS bigint LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, public AS $$
DECLARE
    v_now timestamptz := clock_timestamp();
BEGIN
    IF p_kind NOT IN ('stop', 'fault_reset') THEN
        RAISE EXCEPTION 'operator_command: kind "%" is not stop or fault_reset', p_kind
            USING ERRCODE = 'invalid_parameter_value';
    END IF;
    IF p_lifetime_ms IS NULL OR p_lifetime_ms < 1 OR p_lifetime_ms > 10000 THEN
        RAISE EXCEPTION 'operator_command: lifetime % ms is not in 1..10000', p_lifetime_ms
            USING ERRCODE = 'invalid_parameter_value';
    END IF;
    RETURN issue_command(p_robot_id, NULL, v_now, v_now + p_lifetime_ms * interval '1 ms',
                         CASE p_kind WHEN 'stop' THEN 'mode' ELSE 'fault_reset' END,
                         CASE p_kind WHEN 'stop' THEN 'stop' END,
                         CASE p_kind WHEN 'stop' THEN 0.0::float8 END,
                         NULL, NULL, NULL, 'operator ' || session_user, NULL, NULL);
END $$;

REVOKE ALL ON FUNCTION reserve_command_seq(integer, integer) FROM PUBLIC;
REVOKE ALL ON FUNCTION issue_command(integer, bigint, timestamptz, timestamptz, text, text,
    double precision, double precision, double precision, double precision, text, text, bytea,
    bigint, bigint) FROM PUBLIC;
REVOKE ALL ON FUNCTION operator_command(integer, text, integer) FROM PUBLIC;
GRANT EXECUTE ON FUNCTION reserve_command_seq(integer, integer) TO relay_writer, relay_operator;
GRANT EXECUTE ON FUNCTION issue_command(integer, bigint, timestamptz, timestamptz, text, text,
    double precision, double precision, double precision, double precision, text, text, bytea,
    bigint, bigint) TO relay_writer, relay_operator;
GRANT EXECUTE ON FUNCTION operator_command(integer, text, integer) TO relay_writer, relay_operator;

-- Writers go through issue_command only.
REVOKE INSERT ON commands FROM relay_writer;
GRANT SELECT ON commands, command_acks, robot_events, motor_feedback TO relay_operator;
CREATE POLICY commands_operator ON commands TO relay_operator USING (true);
CREATE POLICY acks_operator ON command_acks TO relay_operator USING (true);
CREATE POLICY events_operator ON robot_events TO relay_operator USING (true);
CREATE POLICY feedback_operator ON motor_feedback TO relay_operator USING (true);

-- Acks: the database's own time of storing, and no ack timed far in its future. Acks held back by
-- an outage legitimately arrive late, so the past is bounded loosely.
ALTER TABLE command_acks ADD COLUMN stored_at timestamptz NOT NULL DEFAULT clock_timestamp();

CREATE FUNCTION command_acks_stamp() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
    NEW.stored_at := clock_timestamp();
    IF NOT isfinite(NEW.received_at) OR NEW.received_at > NEW.stored_at + interval '5 minutes'
       OR NEW.received_at < NEW.stored_at - interval '30 days' THEN
        RAISE EXCEPTION 'ack of seq % for robot %: received_at % is far from the database clock %',
            NEW.seq, NEW.robot_id, NEW.received_at, NEW.stored_at USING ERRCODE = 'check_violation';
    END IF;
    IF NEW.executed_at IS NOT NULL AND (NOT isfinite(NEW.executed_at)
       OR NEW.executed_at > NEW.stored_at + interval '5 minutes'
       OR NEW.executed_at < NEW.received_at - interval '1 second') THEN
        RAISE EXCEPTION 'ack of seq % for robot %: executed_at % is before received_at or far from the database clock',
            NEW.seq, NEW.robot_id, NEW.executed_at USING ERRCODE = 'check_violation';
    END IF;
    RETURN NEW;
END $$;

CREATE TRIGGER command_acks_stamp BEFORE INSERT ON command_acks
    FOR EACH ROW EXECUTE FUNCTION command_acks_stamp();

-- command_latency must answer whatever times a row holds: epochs as numeric, which has
-- infinities and no overflow, instead of timestamp differences, which raise on infinite times.
CREATE OR REPLACE VIEW command_latency WITH (security_invoker = true) AS
    SELECT c.robot_id, c.seq, c.kind, c.mode, c.rule, c.issued_at, a.status, a.reason,
           a.received_at, a.executed_at,
           (extract(epoch FROM a.received_at) - extract(epoch FROM c.issued_at)) * 1000.0
               AS receive_latency_ms,
           (extract(epoch FROM a.executed_at) - extract(epoch FROM c.issued_at)) * 1000.0
               AS execute_latency_ms
    FROM commands c LEFT JOIN command_acks a USING (robot_id, seq);
GRANT SELECT ON command_latency TO relay_operator;

-- One row per run of relay-host: where its scan seqs started, the highest it had assigned when
-- it last wrote, and its counters as of then (final at a clean stop). A run without stopped_at ended without one
-- (killed, crashed, or still running), and scans it assigned but never stored show as missing.
CREATE TABLE host_runs (
    robot_id             integer     NOT NULL,
    run_id               bigint      NOT NULL,
    started_at           timestamptz NOT NULL DEFAULT clock_timestamp(),
    started_by           name        NOT NULL DEFAULT session_user,
    first_scan_seq       bigint      NOT NULL,
    scans_assigned_upto  bigint      NOT NULL,   -- first_scan_seq - 1 until the first scan
    last_seen_at         timestamptz NOT NULL DEFAULT clock_timestamp(),
    stopped_at           timestamptz,
    scans_written        bigint,
    scans_dropped        bigint,
    commands_written     bigint,
    PRIMARY KEY (robot_id, run_id)
);
REVOKE ALL ON host_runs FROM PUBLIC;
GRANT SELECT ON host_runs TO relay_writer, relay_analyst, relay_operator;

-- Starts a run: its scan seqs begin after every seq stored or assigned by an earlier run, so a
-- killed run's lost scans are never reused and stay visible as a gap.
CREATE FUNCTION start_host_run(p_robot_id integer)
RETURNS TABLE (run_id bigint, first_scan_seq bigint)
LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, public AS $$
DECLARE
    v_run bigint;
    v_first bigint;
BEGIN
    PERFORM pg_advisory_xact_lock(hashtext('relay.host_runs'), p_robot_id);
    SELECT coalesce(max(h.run_id), 0) + 1, max(h.scans_assigned_upto)
        INTO v_run, v_first FROM host_runs h WHERE h.robot_id = p_robot_id;
    v_first := greatest(coalesce(v_first, 0),
                        coalesce((SELECT max(s.scan_seq) FROM laser_scans s WHERE s.robot_id = p_robot_id), 0)) + 1;
    INSERT INTO host_runs (robot_id, run_id, first_scan_seq, scans_assigned_upto)
        VALUES (p_robot_id, v_run, v_first, v_first - 1);
    RETURN QUERY SELECT v_run, v_first;
END $$;

-- Progress of a run, written in the same transaction as the host's sensor batches, with the
-- counters as of that commit; p_stopped marks a clean stop with the final counters.
CREATE FUNCTION host_run_progress(p_robot_id integer, p_run_id bigint, p_scans_assigned_upto bigint,
                                  p_scans_written bigint, p_scans_dropped bigint,
                                  p_commands_written bigint, p_stopped boolean)
RETURNS void LANGUAGE sql SECURITY DEFINER SET search_path = pg_catalog, public AS $$
    UPDATE host_runs SET
        scans_assigned_upto = greatest(scans_assigned_upto, p_scans_assigned_upto),
        last_seen_at = clock_timestamp(),
        stopped_at = CASE WHEN p_stopped THEN clock_timestamp() ELSE stopped_at END,
        scans_written = p_scans_written, scans_dropped = p_scans_dropped,
        commands_written = p_commands_written
    WHERE robot_id = p_robot_id AND run_id = p_run_id AND stopped_at IS NULL
$$;

REVOKE ALL ON FUNCTION start_host_run(integer) FROM PUBLIC;
REVOKE ALL ON FUNCTION host_run_progress(integer, bigint, bigint, bigint, bigint, bigint, boolean) FROM PUBLIC;
GRANT EXECUTE ON FUNCTION start_host_run(integer) TO relay_writer;
GRANT EXECUTE ON FUNCTION host_run_progress(integer, bigint, bigint, bigint, bigint, bigint, boolean) TO relay_writer;

-- What each run assigned, stored and lost. scans_missing counts seqs the run assigned that are not
-- in laser_scans: dropped by the host during an outage (counted in scans_dropped at a clean
-- stop) or lost when it was killed (clean = false).
CREATE VIEW host_run_scans WITH (security_invoker = true) AS
    SELECT h.robot_id, h.run_id, h.started_at, h.stopped_at, h.stopped_at IS NOT NULL AS clean,
           h.first_scan_seq, h.scans_assigned_upto,
           h.scans_assigned_upto - h.first_scan_seq + 1 AS scans_assigned,
           s.stored AS scans_stored,
           h.scans_assigned_upto - h.first_scan_seq + 1 - s.stored AS scans_missing,
           h.scans_written, h.scans_dropped
    FROM host_runs h
    CROSS JOIN LATERAL (SELECT count(*) AS stored FROM laser_scans l
                        WHERE l.robot_id = h.robot_id AND l.scan_seq BETWEEN h.first_scan_seq
                              AND h.scans_assigned_upto) s;
GRANT SELECT ON host_run_scans TO relay_writer, relay_analyst, relay_operator;

-- What a read-only or robot login does not need: temporary tables (the host and the robot stage
-- COPY batches in them) and, where the migrating role may change them, large objects.
DO $$
BEGIN
    EXECUTE format('REVOKE TEMPORARY ON DATABASE %I FROM PUBLIC', current_database());
    EXECUTE format('GRANT TEMPORARY ON DATABASE %I TO relay_writer, relay_executor', current_database());
    IF (SELECT rolsuper FROM pg_roles WHERE rolname = current_user) THEN
        REVOKE EXECUTE ON FUNCTION lo_creat(integer), lo_create(oid), lo_from_bytea(oid, bytea),
            lo_import(text), lo_import(text, oid) FROM PUBLIC;
    ELSE
        RAISE NOTICE 'large objects stay creatable by every login: revoking lo_create needs a superuser';
    END IF;
END $$;

-- Provisioning, run by the database owner: a login of one kind (host, robot, analyst, operator)
-- with a connection limit, so that no flood of one kind of login can take the slots the robots
-- and hosts need. Analysts also get statement and idle-in-transaction timeouts and read-only
-- transactions. Re-running it updates the login.
CREATE FUNCTION relay_provision_login(p_login text, p_kind text, p_robot_id integer DEFAULT NULL,
                                      p_connection_limit integer DEFAULT NULL)
RETURNS text LANGUAGE plpgsql SET search_path = pg_catalog, public AS $$
DECLARE
    v_group text;
    v_limit integer;
BEGIN
    CASE p_kind
        WHEN 'host' THEN v_group := 'relay_writer'; v_limit := 8;
        WHEN 'robot' THEN v_group := 'relay_executor'; v_limit := 4;
        WHEN 'analyst' THEN v_group := 'relay_analyst'; v_limit := 10;
        WHEN 'operator' THEN v_group := 'relay_operator'; v_limit := 4;
        ELSE RAISE EXCEPTION 'login kind "%" is not host, robot, analyst or operator', p_kind
                 USING ERRCODE = 'invalid_parameter_value';
    END CASE;
    IF p_kind = 'robot' AND p_robot_id IS NULL THEN
        RAISE EXCEPTION 'a robot login needs its robot id' USING ERRCODE = 'invalid_parameter_value';
    END IF;
    v_limit := coalesce(p_connection_limit, v_limit);
    IF v_limit < 1 THEN
        RAISE EXCEPTION 'connection limit % is not positive', v_limit USING ERRCODE = 'invalid_parameter_value';
    END IF;
    IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = p_login) THEN
        EXECUTE format('CREATE ROLE %I LOGIN', p_login);
    END IF;
    EXECUTE format('ALTER ROLE %I LOGIN CONNECTION LIMIT %s', p_login, v_limit);
    EXECUTE format('GRANT %I TO %I', v_group, p_login);
    -- A transaction left open after reserve_command_seq holds every writer of that robot: no
    -- session of the relay's own may idle inside one for long.
    IF p_kind <> 'analyst' THEN
        EXECUTE format('ALTER ROLE %I IN DATABASE %I SET idle_in_transaction_session_timeout = %L', p_login, current_database(), '5s');
    END IF;
    IF p_kind = 'analyst' THEN
        EXECUTE format('ALTER ROLE %I IN DATABASE %I SET statement_timeout = %L', p_login, current_database(), '30s');
        EXECUTE format('ALTER ROLE %I IN DATABASE %I SET idle_in_transaction_session_timeout = %L', p_login, current_database(), '60s');
        EXECUTE format('ALTER ROLE %I IN DATABASE %I SET default_transaction_read_only = on', p_login, current_database());
    END IF;
    IF p_kind = 'robot' THEN
        INSERT INTO robot_logins (role_name, robot_id) VALUES (p_login, p_robot_id)
            ON CONFLICT (role_name) DO UPDATE SET robot_id = EXCLUDED.robot_id;
    END IF;
    RETURN p_login;
END $$;
REVOKE ALL ON FUNCTION relay_provision_login(text, text, integer, integer) FROM PUBLIC;

GRANT SELECT ON robot_logins TO relay_operator;
