-- The seq trigger of 001 read the robot's last seq as max(seq). On a table the planner believes
-- small (fresh, never analyzed) that is planned as an aggregate over every index entry of the
-- robot, each checked against the heap, and the plan is cached for the session: a writer
-- issuing a block of 10,000 commands in one transaction then spent O(n^2) in the trigger (10.7 s
-- instead of 0.8 s here). ORDER BY seq DESC LIMIT 1 is planned as one backward step of the
-- primary key whatever the statistics say.
CREATE OR REPLACE FUNCTION commands_seq_increasing() RETURNS trigger LANGUAGE plpgsql AS $$
DECLARE
    last_seq bigint;
BEGIN
    SELECT c.seq INTO last_seq FROM commands c WHERE c.robot_id = NEW.robot_id
        ORDER BY c.seq DESC LIMIT 1;
    IF last_seq IS NOT NULL AND NEW.seq <= last_seq THEN
        RAISE EXCEPTION 'command seq % for robot % does not follow the last seq %',
            NEW.seq, NEW.robot_id, last_seq USING ERRCODE = 'unique_violation';
    END IF;
    RETURN NEW;
END $$;
