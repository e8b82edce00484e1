"""pg/records.py: the log's flat rows and the records built from them, field by field."""

from __future__ import annotations

from visiwalk.pg.records import ROW_FIELDS, IterationLog, IterationRecord, SolveRecord, record_from_row


def _row(k):
    # every field distinct, so that a field read from the wrong column shows
    return (k, 0.1 * k, f"mode{k}", 1.0 + k, 2.0 + k, f"o{k}", True, False,
            3.0 + k, 4.0 + k, f"p{k}", False, True, 5.0 + k, 6.0 + k, 7.0 + k)


def test_a_row_becomes_its_record_field_by_field():
    assert len(ROW_FIELDS) == len(_row(0))
    assert record_from_row(_row(2)) == IterationRecord(
        iteration=2, time=0.2, mode="mode2",
        orientation=SolveRecord(build_time=3.0, solve_time=4.0, status="o2", found=True, softened=False),
        position=SolveRecord(build_time=5.0, solve_time=6.0, status="p2", found=False, softened=True),
        reference_time=7.0, total_time=8.0, heading_reference=9.0)


def test_the_log_gives_the_last_record_and_any_range_of_rows():
    log = IterationLog()
    assert len(log) == 0 and log.records() == ()
    log.rows.extend(_row(k) for k in range(5))
    assert len(log) == 5
    assert log.record().iteration == 4
    assert log.record(1).iteration == 1
    assert [record.iteration for record in log.records()] == [0, 1, 2, 3, 4]
    assert [record.iteration for record in log.records(2)] == [2, 3, 4]
    assert [record.iteration for record in log.records(1, 3)] == [1, 2]
