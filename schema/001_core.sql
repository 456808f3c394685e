-- Core tables of the relay. Every table is keyed with robot_id first so it can later be
-- distributed (partitioned or sharded) by robot.

-- Commands from the host computer to one robot. kind and mode are text on purpose: the robot
-- validates every row and acks what it does not understand, so a bad row is never lost or
-- silently coerced by the database.
CREATE TABLE commands (
    robot_id    integer          NOT NULL,
    seq         bigint           NOT NULL CHECK (seq > 0),
    issued_at   timestamptz      NOT NULL DEFAULT clock_timestamp(),
    expires_at  timestamptz      NOT NULL,
    kind        text             NOT NULL,   -- 'mode' (paper Table 1) or 'twist'
    mode        text,                        -- forward, backward, left, right, left_forward, ...
    speed_mps   double precision,            -- magnitude for mode commands
    vx_mps      double precision,            -- twist commands, REP-103 base frame
    vy_mps      double precision,
    wz_radps    double precision,
    rule        text,                        -- which host rule produced the command
    PRIMARY KEY (robot_id, seq)
);

-- seq is strictly increasing per robot: a row that does not extend the sequence is refused, so
-- a robot that remembers its last handled seq can never be made to replay or skip backwards.
CREATE FUNCTION commands_seq_increasing() RETURNS trigger LANGUAGE plpgsql AS $$
DECLARE
    last_seq bigint;
BEGIN
    SELECT max(seq) INTO last_seq FROM commands WHERE robot_id = NEW.robot_id;
    IF last_seq IS NOT NULL AND NEW.seq <= last_seq THEN
        RAISE EXCEPTION 'command seq % for robot % does not follow the last seq %',
            NEW.seq, NEW.robot_id, last_seq USING ERRCODE = 'unique_violation';
    END IF;
    RETURN NEW;
END $$;

CREATE TRIGGER commands_seq_increasing BEFORE INSERT ON commands
    FOR EACH ROW EXECUTE FUNCTION commands_seq_increasing();

-- Wakes the robot as soon as the inserting transaction commits; the robot's 100 ms poll stays
-- the guaranteed path. The payload is the robot id so each robot can ignore the others.
CREATE FUNCTION commands_notify() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
    PERFORM pg_notify('relay_commands', NEW.robot_id::text);
    RETURN NULL;
END $$;

CREATE TRIGGER commands_notify AFTER INSERT ON commands
    FOR EACH ROW EXECUTE FUNCTION commands_notify();

-- Exactly one ack per command: the primary key makes a second ack an error.
CREATE TABLE command_acks (
    robot_id     integer     NOT NULL,
    seq          bigint      NOT NULL,
    status       text        NOT NULL CHECK (status IN ('executed', 'rejected', 'superseded', 'expired')),
    reason       text        NOT NULL DEFAULT '',
    received_at  timestamptz NOT NULL,
    executed_at  timestamptz,
    PRIMARY KEY (robot_id, seq),
    FOREIGN KEY (robot_id, seq) REFERENCES commands (robot_id, seq)
);

-- The sensor data table of the mobile-robot paper (section 6): step, data, timestamp as 32-bit
-- integers and time as varchar(50), plus the robot and the scan the point belongs to.
CREATE TABLE laser_points (
    robot_id    integer     NOT NULL,
    scan_seq    bigint      NOT NULL,
    step        integer     NOT NULL,
    data        integer     NOT NULL,      -- range in mm
    "timestamp" integer     NOT NULL,      -- sensor timestamp in ms (24-bit, wraps)
    "time"      varchar(50) NOT NULL,      -- host time as text, as in the paper
    PRIMARY KEY (robot_id, scan_seq, step)
);

-- The everyday form: one row per scan, ranges as an array indexed by step - start_step + 1.
CREATE TABLE laser_scans (
    robot_id          integer     NOT NULL,
    scan_seq          bigint      NOT NULL,
    sensor_time_ms    integer     NOT NULL,
    host_time         timestamptz NOT NULL,
    start_step        integer     NOT NULL DEFAULT 0,
    end_step          integer     NOT NULL DEFAULT 1080,
    angle_min_rad     double precision NOT NULL DEFAULT -2.356194490192345,
    angle_step_rad    double precision NOT NULL DEFAULT 0.004363323129985824,
    ranges_mm         integer[]   NOT NULL,
    intensities       integer[],
    PRIMARY KEY (robot_id, scan_seq),
    CHECK (cardinality(ranges_mm) = end_step - start_step + 1),
    CHECK (intensities IS NULL OR cardinality(intensities) = cardinality(ranges_mm))
);
CREATE INDEX laser_scans_time ON laser_scans (robot_id, host_time);

-- Perception results per camera frame: the recognized target, moving blobs, dynamic obstacles
-- and the grasp bin. idx numbers the detections of one kind within a frame.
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
    PRIMARY KEY (robot_id, frame_seq, kind, idx)
);
CREATE INDEX detections_time ON detections (robot_id, "time");

-- What the drives report back: per-wheel velocity, CiA 402 statusword and faults.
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
);
