-- command_latency (006) computed each latency from numeric epochs, exact and safe for any time a
-- row holds, but numeric arithmetic on every row made it the slowest history question: an hour
-- of one robot at 10 commands a second (36,000 rows) took about 77 ms to compute, 38 ms in
-- float8. Rows with plausible times now subtract as timestamps, exact to the microsecond in
-- float8; infinite or absurd times (old rows from before 006's checks) still answer, from float8
-- epochs (infinities stay infinities, a difference of ages is as exact as float8 allows). The
-- columns become double precision, so the view is made again with its grants.
DROP VIEW command_latency;
CREATE VIEW command_latency WITH (security_invoker = true) AS
    SELECT c.robot_id, c.seq, c.kind, c.mode, c.rule, c.issued_at, a.status, a.reason,
           a.received_at, a.executed_at,
           CASE WHEN c.issued_at BETWEEN '1900-01-01 00:00:00+00' AND '3000-01-01 00:00:00+00'
                 AND a.received_at BETWEEN '1900-01-01 00:00:00+00' AND '3000-01-01 00:00:00+00'
                THEN date_part('epoch', a.received_at - c.issued_at) * 1000.0
                ELSE (date_part('epoch', a.received_at) - date_part('epoch', c.issued_at)) * 1000.0
           END AS receive_latency_ms,
           CASE WHEN c.issued_at BETWEEN '1900-01-01 00:00:00+00' AND '3000-01-01 00:00:00+00'
                 AND a.executed_at BETWEEN '1900-01-01 00:00:00+00' AND '3000-01-01 00:00:00+00'
                THEN date_part('epoch', a.executed_at - c.issued_at) * 1000.0
                ELSE (date_part('epoch', a.executed_at) - date_part('epoch', c.issued_at)) * 1000.0
           END AS execute_latency_ms
    FROM commands c LEFT JOIN command_acks a USING (robot_id, seq);
GRANT SELECT ON command_latency TO relay_writer, relay_executor, relay_analyst, relay_operator;
