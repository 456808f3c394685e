-- Commands from the pick cell's host (the camera side) to a jointed arm, kept safe the way the
-- robot's are (001, 002, 006, 008):
--
-- * seqs are strictly increasing per arm, handed out by reserve_arm_command_seq under a per-arm
--   row lock held until commit, so commit order never contradicts seq order; writers store rows
--   only through issue_arm_command, which is idempotent for a (host_run, host_ref);
-- * every row is bounded by CHECK constraints (finite times and joint targets, a lease that is
--   positive and at most 600 s, the pick time inside the lease, text sizes, signature shape),
--   and a trigger refuses a row whose lease is already over by the database's clock;
-- * each row may carry an Ed25519 signature made by the host over every field the arm acts on
--   (relay::signing::canonical_arm_command_bytes); the arm verifies it, the database stores it;
-- * exactly one ack per command, stamped with the database's clock, with the pick's outcome;
-- * arm logins (group relay_arm, provisioned by relay_provision_login with kind 'arm') see and
--   ack only their own arm's commands; nobody but the owner updates or deletes anything.

DO $$
BEGIN
    IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = 'relay_arm') THEN
        BEGIN
            CREATE ROLE relay_arm NOLOGIN;
        EXCEPTION WHEN duplicate_object OR unique_violation THEN
            NULL;  -- created concurrently by the migration of another database
        END;
    END IF;
END $$;

-- Which arm each arm login speaks for (robot_logins' sibling).
CREATE TABLE arm_logins (
    role_name  name    PRIMARY KEY,
    arm_id     integer NOT NULL CHECK (arm_id > 0)
);
REVOKE ALL ON arm_logins FROM PUBLIC;
GRANT SELECT ON arm_logins TO relay_arm, relay_writer, relay_analyst, relay_operator;

-- One timed move of one arm: be at the joint targets, gripper in the given state, at
-- at_pick_time. A pick closes the gripper on a part (gripper 'closed' with a part_id); a place
-- opens it over the bin. gripper is text, like the robot's kind: the arm validates every row
-- and acks what it does not understand.
CREATE TABLE arm_commands (
    arm_id        integer          NOT NULL CHECK (arm_id > 0),
    seq           bigint           NOT NULL CHECK (seq > 0),
    issued_at     timestamptz      NOT NULL DEFAULT clock_timestamp(),
    expires_at    timestamptz      NOT NULL,   -- the lease: the arm holds still after it
    -- Joint targets in the arm's own frame: base rotation, then the planar 2R shoulder and elbow.
    base_deg      double precision NOT NULL,
    shoulder_deg  double precision NOT NULL,
    elbow_deg     double precision NOT NULL,
    gripper       text             NOT NULL,
    at_pick_time  timestamptz      NOT NULL,   -- when the arm must be at the targets
    part_id       bigint,                      -- the part the move is for (NULL: none)
    rule          text             NOT NULL DEFAULT '',   -- why the host issued it
    key_id        text,
    signature     bytea,
    host_run      bigint,
    host_ref      bigint,
    issued_by     name             NOT NULL DEFAULT session_user,
    stored_at     timestamptz      NOT NULL DEFAULT clock_timestamp(),
    PRIMARY KEY (arm_id, seq),
    CONSTRAINT arm_commands_times_finite CHECK (
        isfinite(issued_at) AND isfinite(expires_at) AND isfinite(at_pick_time)),
    CONSTRAINT arm_commands_lease_positive CHECK (expires_at > issued_at),
    -- Epochs, not a timestamp difference: the server's interval arithmetic wraps on extreme
    -- times. A move scheduled from a camera frame is due within seconds; ten minutes is generous.
    CONSTRAINT arm_commands_lease_bounded CHECK (
        extract(epoch FROM expires_at) - extract(epoch FROM issued_at) <= 600),
    CONSTRAINT arm_commands_times_plausible CHECK (
        issued_at > '2000-01-01 00:00+00' AND issued_at < '2200-01-01 00:00+00'),
    -- A pick time outside the lease is a move the arm could never make while it holds.
    CONSTRAINT arm_commands_pick_in_lease CHECK (
        at_pick_time >= issued_at AND at_pick_time <= expires_at),
    CONSTRAINT arm_commands_joints_finite CHECK (
        relay_finite(base_deg) AND relay_finite(shoulder_deg) AND relay_finite(elbow_deg)),
    -- Every revolute angle has one representative in [-180, 180], which is what the host's
    -- inverse kinematics (atan2) produces; the arm checks its own, tighter, servo limits.
    CONSTRAINT arm_commands_joints_in_range CHECK (
        base_deg BETWEEN -180 AND 180 AND shoulder_deg BETWEEN -180 AND 180 AND
        elbow_deg BETWEEN -180 AND 180),
    CONSTRAINT arm_commands_gripper_known CHECK (gripper IN ('open', 'closed')),
    CONSTRAINT arm_commands_part_positive CHECK (part_id IS NULL OR part_id > 0),
    CONSTRAINT arm_commands_text_bounded CHECK (
        octet_length(rule) <= 200 AND coalesce(octet_length(key_id), 0) <= 64),
    CONSTRAINT arm_commands_signature_shape CHECK (
        (key_id IS NULL AND signature IS NULL) OR
        (key_id IS NOT NULL AND octet_length(signature) = 64)),
    CONSTRAINT arm_commands_host_ref_pair CHECK ((host_run IS NULL) = (host_ref IS NULL))
);

CREATE UNIQUE INDEX arm_commands_host_ref ON arm_commands (arm_id, host_run, host_ref)
    WHERE host_run IS NOT NULL;
-- The history questions (017) read commands by their pick time and by when they were issued.
CREATE INDEX arm_commands_at_pick_time ON arm_commands (arm_id, at_pick_time);
CREATE INDEX arm_commands_issued_at ON arm_commands (arm_id, issued_at);

-- seq strictly increasing per arm. ORDER BY ... LIMIT 1, not max(): one backward step of the
-- primary key whatever the planner believes about the table's size (008).
CREATE FUNCTION arm_commands_seq_increasing() RETURNS trigger LANGUAGE plpgsql AS $$
DECLARE
    last_seq bigint;
BEGIN
    SELECT c.seq INTO last_seq FROM arm_commands c WHERE c.arm_id = NEW.arm_id
        ORDER BY c.seq DESC LIMIT 1;
    IF last_seq IS NOT NULL AND NEW.seq <= last_seq THEN
        RAISE EXCEPTION 'arm command seq % for arm % does not follow the last seq %',
            NEW.seq, NEW.arm_id, last_seq USING ERRCODE = 'unique_violation';
    END IF;
    RETURN NEW;
END $$;

CREATE TRIGGER arm_commands_seq_increasing BEFORE INSERT ON arm_commands
    FOR EACH ROW EXECUTE FUNCTION arm_commands_seq_increasing();

-- A lease already over when the row is stored is a move the arm must never make: refused here
-- rather than left to the arm. Also no row dated far in the database's future (a host clock
-- gone wrong), and the database, not the writer, says who stored the row and when.
CREATE FUNCTION arm_commands_lease_current() RETURNS trigger LANGUAGE plpgsql AS $$
DECLARE
    v_now timestamptz := clock_timestamp();
BEGIN
    IF NEW.expires_at <= v_now THEN
        RAISE EXCEPTION 'arm command seq % for arm %: its lease ended at %, before it was stored (database clock %)',
            NEW.seq, NEW.arm_id, NEW.expires_at, v_now USING ERRCODE = 'check_violation';
    END IF;
    IF NEW.issued_at > v_now + interval '5 minutes' THEN
        RAISE EXCEPTION 'arm command seq % for arm %: issued_at % is in the database''s future (database clock %)',
            NEW.seq, NEW.arm_id, NEW.issued_at, v_now USING ERRCODE = 'check_violation';
    END IF;
    NEW.issued_by := session_user;
    NEW.stored_at := v_now;
    RETURN NEW;
END $$;

CREATE TRIGGER arm_commands_lease_current BEFORE INSERT ON arm_commands
    FOR EACH ROW EXECUTE FUNCTION arm_commands_lease_current();

-- The channel an arm LISTENs on: one per arm, so an arm is woken only by its own commands
-- (relay_commands of 001 carries every robot's). The payload is the arm id, as there.
CREATE FUNCTION arm_commands_channel(p_arm_id integer) RETURNS text
LANGUAGE sql IMMUTABLE PARALLEL SAFE AS $$
    SELECT 'relay_arm_commands_' || p_arm_id::text
$$;

-- Wakes the arm when the inserting transaction commits; the arm's poll stays the guaranteed
-- path, and any login can NOTIFY the channel too, which only makes the arm poll sooner.
CREATE FUNCTION arm_commands_notify() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
    PERFORM pg_notify(arm_commands_channel(NEW.arm_id), NEW.arm_id::text);
    RETURN NULL;
END $$;

CREATE TRIGGER arm_commands_notify AFTER INSERT ON arm_commands
    FOR EACH ROW EXECUTE FUNCTION arm_commands_notify();

-- The last seq handed out per arm; its row is the per-arm lock (command_sequences' sibling).
CREATE TABLE arm_command_sequences (
    arm_id    integer PRIMARY KEY,
    last_seq  bigint  NOT NULL CHECK (last_seq >= 0)
);
REVOKE ALL ON arm_command_sequences FROM PUBLIC;
GRANT SELECT ON arm_command_sequences TO relay_writer, relay_analyst;

-- Reserves p_count consecutive seqs for arm p_arm_id and returns the first. The arm's sequence
-- row stays locked until this transaction ends: no other writer commits a command for the arm
-- in between.
CREATE FUNCTION reserve_arm_command_seq(p_arm_id integer, p_count integer DEFAULT 1)
RETURNS bigint LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, public AS $$
DECLARE
    v_last bigint;
BEGIN
    IF p_arm_id IS NULL OR p_arm_id < 1 OR p_count IS NULL OR p_count < 1 OR p_count > 100000 THEN
        RAISE EXCEPTION 'reserve_arm_command_seq: arm % count % is not an arm and a count in 1..100000',
            p_arm_id, p_count USING ERRCODE = 'invalid_parameter_value';
    END IF;
    INSERT INTO arm_command_sequences AS s (arm_id, last_seq)
        VALUES (p_arm_id, coalesce((SELECT max(seq) FROM arm_commands WHERE arm_id = p_arm_id), 0) + p_count)
        ON CONFLICT (arm_id) DO UPDATE SET last_seq = s.last_seq + p_count
        RETURNING last_seq INTO v_last;
    RETURN v_last - p_count + 1;
END $$;

-- Stores one arm command at a seq reserved in this transaction (p_seq NULL: at the next seq,
-- reserved here) and returns the seq. A (p_host_run, p_host_ref) already stored is not stored
-- again: its seq is returned, so a writer retrying a batch after a lost commit reply stores
-- nothing twice.
CREATE FUNCTION issue_arm_command(
    p_arm_id integer, p_seq bigint, p_issued_at timestamptz, p_expires_at timestamptz,
    p_base_deg double precision, p_shoulder_deg double precision, p_elbow_deg double precision,
    p_gripper text, p_at_pick_time timestamptz, p_part_id bigint, p_rule text, p_key_id text,
    p_signature bytea, p_host_run bigint DEFAULT NULL, p_host_ref bigint DEFAULT NULL)
RETURNS bigint LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, public AS $$
DECLARE
    v_last bigint;
    v_existing bigint;
    v_seq bigint := p_seq;
BEGIN
    IF p_host_run IS NOT NULL THEN
        SELECT seq INTO v_existing FROM arm_commands
            WHERE arm_id = p_arm_id AND host_run = p_host_run AND host_ref = p_host_ref;
        IF FOUND THEN
            RETURN v_existing;
        END IF;
    END IF;
    IF v_seq IS NULL THEN
        v_seq := reserve_arm_command_seq(p_arm_id);
    END IF;
    -- Waits for a reservation another transaction holds; the trigger then refuses anything not
    -- above the stored seqs.
    SELECT last_seq INTO v_last FROM arm_command_sequences WHERE arm_id = p_arm_id FOR UPDATE;
    IF v_last IS NULL OR v_seq > v_last THEN
        RAISE EXCEPTION 'arm command seq % for arm % was not reserved (reserve_arm_command_seq)',
            v_seq, p_arm_id USING ERRCODE = 'invalid_parameter_value';
    END IF;
    INSERT INTO arm_commands (arm_id, seq, issued_at, expires_at, base_deg, shoulder_deg,
                              elbow_deg, gripper, at_pick_time, part_id, rule, key_id, signature,
                              host_run, host_ref)
        VALUES (p_arm_id, v_seq, p_issued_at, p_expires_at, p_base_deg, p_shoulder_deg,
                p_elbow_deg, p_gripper, p_at_pick_time, p_part_id, coalesce(p_rule, ''),
                p_key_id, p_signature, p_host_run, p_host_ref);
    RETURN v_seq;
END $$;

REVOKE ALL ON FUNCTION reserve_arm_command_seq(integer, integer) FROM PUBLIC;
REVOKE ALL ON FUNCTION issue_arm_command(integer, bigint, timestamptz, timestamptz,
    double precision, double precision, double precision, text, timestamptz, bigint, text, text,
    bytea, bigint, bigint) FROM PUBLIC;
GRANT EXECUTE ON FUNCTION reserve_arm_command_seq(integer, integer) TO relay_writer;
GRANT EXECUTE ON FUNCTION issue_arm_command(integer, bigint, timestamptz, timestamptz,
    double precision, double precision, double precision, text, timestamptz, bigint, text, text,
    bytea, bigint, bigint) TO relay_writer;

-- Exactly one ack per command (the primary key). A rejection says why; only an executed move
-- has an executed_at, and only an executed pick has a pick outcome: 'picked' or 'missed', NULL
-- when the arm cannot tell.
CREATE TABLE arm_command_acks (
    arm_id        integer     NOT NULL,
    seq           bigint      NOT NULL,
    status        text        NOT NULL,
    reason        text        NOT NULL DEFAULT '',
    pick_outcome  text,
    received_at   timestamptz NOT NULL,
    executed_at   timestamptz,
    stored_at     timestamptz NOT NULL DEFAULT clock_timestamp(),
    PRIMARY KEY (arm_id, seq),
    FOREIGN KEY (arm_id, seq) REFERENCES arm_commands (arm_id, seq),
    CONSTRAINT arm_command_acks_status_known CHECK (
        status IN ('executed', 'rejected', 'superseded', 'expired')),
    CONSTRAINT arm_command_acks_rejection_reason CHECK (status <> 'rejected' OR reason <> ''),
    CONSTRAINT arm_command_acks_reason_bounded CHECK (octet_length(reason) <= 500),
    CONSTRAINT arm_command_acks_executed_time CHECK (
        (executed_at IS NOT NULL) = (status = 'executed')),
    CONSTRAINT arm_command_acks_pick_known CHECK (
        pick_outcome IS NULL OR pick_outcome IN ('picked', 'missed')),
    CONSTRAINT arm_command_acks_pick_when_executed CHECK (
        pick_outcome IS NULL OR status = 'executed')
);

-- The database's own time of storing, and no ack timed far from its clock (as command_acks,
-- 006). A pick outcome only on a command that picks: it closes the gripper on a part. The
-- command is read as the acking login sees it; one it cannot see is left to row security and
-- the foreign key to refuse.
CREATE FUNCTION arm_command_acks_stamp() RETURNS trigger LANGUAGE plpgsql AS $$
DECLARE
    v_gripper text;
    v_part bigint;
BEGIN
    NEW.stored_at := clock_timestamp();
    IF NOT isfinite(NEW.received_at) OR NEW.received_at > NEW.stored_at + interval '5 minutes'
       OR NEW.received_at < NEW.stored_at - interval '30 days' THEN
        RAISE EXCEPTION 'ack of seq % for arm %: received_at % is far from the database clock %',
            NEW.seq, NEW.arm_id, NEW.received_at, NEW.stored_at USING ERRCODE = 'check_violation';
    END IF;
    IF NEW.executed_at IS NOT NULL AND (NOT isfinite(NEW.executed_at)
       OR NEW.executed_at > NEW.stored_at + interval '5 minutes'
       OR NEW.executed_at < NEW.received_at - interval '1 second') THEN
        RAISE EXCEPTION 'ack of seq % for arm %: executed_at % is before received_at or far from the database clock',
            NEW.seq, NEW.arm_id, NEW.executed_at USING ERRCODE = 'check_violation';
    END IF;
    IF NEW.pick_outcome IS NOT NULL THEN
        SELECT c.gripper, c.part_id INTO v_gripper, v_part FROM arm_commands c
            WHERE c.arm_id = NEW.arm_id AND c.seq = NEW.seq;
        IF FOUND AND (v_gripper <> 'closed' OR v_part IS NULL) THEN
            RAISE EXCEPTION 'ack of seq % for arm %: pick outcome "%" on a command that picks no part (gripper %, part %)',
                NEW.seq, NEW.arm_id, NEW.pick_outcome, v_gripper, coalesce(v_part::text, 'none')
                USING ERRCODE = 'check_violation';
        END IF;
    END IF;
    RETURN NEW;
END $$;

CREATE TRIGGER arm_command_acks_stamp BEFORE INSERT ON arm_command_acks
    FOR EACH ROW EXECUTE FUNCTION arm_command_acks_stamp();

-- Why the arm did what it did beyond single commands (robot_events' sibling, 005): its lease
-- watchdog holding it, the database and the link to its controller going and coming back.
-- A history table, partitioned by time like robot_events (010).
CREATE TABLE arm_events (
    arm_id  integer     NOT NULL,
    "time"  timestamptz NOT NULL,
    event   text        NOT NULL CHECK (event IN ('started', 'stopped', 'lease_expired',
                                                  'database_lost', 'database_back',
                                                  'link_lost', 'link_back', 'fault')),
    detail  text        NOT NULL DEFAULT '' CHECK (octet_length(detail) <= 500),
    PRIMARY KEY (arm_id, "time", event, detail)
) PARTITION BY RANGE ("time");
CREATE TABLE public.arm_events_default PARTITION OF arm_events DEFAULT;
INSERT INTO history_tables VALUES ('arm_events', 'time', 'public.arm_events_default'::regclass);
DO $$
BEGIN
    FOR d IN 0..3 LOOP
        PERFORM relay_history_create_partition('arm_events', now() + d * interval '1 day');
    END LOOP;
END $$;

-- Privileges. The host writes commands through issue_arm_command only and reads the outcomes;
-- an arm reads its commands and writes its acks and events; analysts and operators read.
REVOKE ALL ON arm_commands, arm_command_acks, arm_events FROM PUBLIC;
GRANT SELECT ON arm_commands, arm_command_acks TO relay_writer, relay_analyst, relay_operator;
GRANT SELECT ON arm_events TO relay_writer, relay_analyst, relay_operator;
GRANT SELECT ON arm_commands TO relay_arm;
GRANT SELECT, INSERT ON arm_command_acks, arm_events TO relay_arm;

ALTER TABLE arm_commands ENABLE ROW LEVEL SECURITY;
ALTER TABLE arm_command_acks ENABLE ROW LEVEL SECURITY;
ALTER TABLE arm_events ENABLE ROW LEVEL SECURITY;

CREATE POLICY arm_commands_own_arm ON arm_commands TO relay_arm
    USING (arm_id IN (SELECT arm_id FROM arm_logins WHERE role_name = current_user));
CREATE POLICY arm_acks_own_arm ON arm_command_acks TO relay_arm
    USING (arm_id IN (SELECT arm_id FROM arm_logins WHERE role_name = current_user))
    WITH CHECK (arm_id IN (SELECT arm_id FROM arm_logins WHERE role_name = current_user));
CREATE POLICY arm_events_own_arm ON arm_events TO relay_arm
    USING (arm_id IN (SELECT arm_id FROM arm_logins WHERE role_name = current_user))
    WITH CHECK (arm_id IN (SELECT arm_id FROM arm_logins WHERE role_name = current_user));

CREATE POLICY arm_commands_read ON arm_commands TO relay_writer, relay_analyst, relay_operator
    USING (true);
CREATE POLICY arm_acks_read ON arm_command_acks TO relay_writer, relay_analyst, relay_operator
    USING (true);
CREATE POLICY arm_events_read ON arm_events TO relay_writer, relay_analyst, relay_operator
    USING (true);

-- relay_provision_login (006) with one more kind: 'arm', whose third argument is the arm id.
-- Same signature, so its grants (the owner's only) stay.
CREATE OR REPLACE FUNCTION relay_provision_login(p_login text, p_kind text, p_robot_id integer DEFAULT NULL,
                                                 p_connection_limit integer DEFAULT NULL)
RETURNS text LANGUAGE plpgsql SET search_path = pg_catalog, public AS $$
DECLARE
    v_group text;
    v_limit integer;
BEGIN
    CASE p_kind
        WHEN 'host' THEN v_group := 'relay_writer'; v_limit := 8;
        WHEN 'robot' THEN v_group := 'relay_executor'; v_limit := 4;
        WHEN 'arm' THEN v_group := 'relay_arm'; v_limit := 4;
        WHEN 'analyst' THEN v_group := 'relay_analyst'; v_limit := 10;
        WHEN 'operator' THEN v_group := 'relay_operator'; v_limit := 4;
        ELSE RAISE EXCEPTION 'login kind "%" is not host, robot, arm, analyst or operator', p_kind
                 USING ERRCODE = 'invalid_parameter_value';
    END CASE;
    IF p_kind = 'robot' AND p_robot_id IS NULL THEN
        RAISE EXCEPTION 'a robot login needs its robot id' USING ERRCODE = 'invalid_parameter_value';
    END IF;
    IF p_kind = 'arm' AND (p_robot_id IS NULL OR p_robot_id < 1) THEN
        RAISE EXCEPTION 'an arm login needs its arm id (a positive integer, given %)',
            coalesce(p_robot_id::text, 'none') USING ERRCODE = 'invalid_parameter_value';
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
    IF p_kind = 'arm' THEN
        INSERT INTO arm_logins (role_name, arm_id) VALUES (p_login, p_robot_id)
            ON CONFLICT (role_name) DO UPDATE SET arm_id = EXCLUDED.arm_id;
    END IF;
    RETURN p_login;
END $$;
