"""
Session folders, atomic state files, and the listing behind ``pbd sessions``.

Every test runs with ROS_HOME in its own temporary folder: nothing is written to ~/.ros.
"""
import json
import os
import subprocess
import sys

import pytest

from pbd_learner.demonstration_store import DemonstrationStore
from pbd_tools import session_folders
from pbd_tools.session_folders import RecordLog, StateFile


@pytest.fixture(autouse=True)
def ros_home(tmp_path, monkeypatch):
    home = tmp_path / "ros_home"
    monkeypatch.setenv("ROS_HOME", str(home))
    return home


def test_new_ids_are_valid_unique_and_start_with_the_time():
    ids = [session_folders.new_session_id() for _ in range(500)]
    assert len(set(ids)) == len(ids)
    for session_id in ids:
        assert session_folders.check_session_id(session_id) == session_id
        assert session_folders.session_id_refusal(session_id) is None
    stamp = ids[0].split("-")
    assert len(stamp) == 3 and stamp[0].isdigit() and len(stamp[0]) == 8


@pytest.mark.parametrize("bad", ["", ".hidden", "..", "a/b", "a b", "x" * 101, "ü"])
def test_bad_ids_are_refused_with_the_reason(bad):
    with pytest.raises(ValueError, match="bad session id"):
        session_folders.check_session_id(bad)
    with pytest.raises(ValueError):
        session_folders.session_dir(bad)
    if bad:   # "" means "no session" for a node's parameter
        assert "bad session id" in session_folders.session_id_refusal(bad)
    else:
        assert session_folders.session_id_refusal(bad) is None


def test_a_request_of_another_session_or_of_no_session_id_is_refused():
    refusal = session_folders.request_refusal
    # taken: its own session, none named (by hand), or a server of no session
    for own, named in (("sess-a", "sess-a"), ("sess-a", ""), ("", "sess-b"), ("", "")):
        assert refusal(own, named, "judge request") is None, (own, named)
    assert refusal("sess-a", "sess-b", "judge request") == \
        "judge request is of session 'sess-b', not of this one (sess-a): refused"
    # no session id at all: refused whatever the server's session, quoted in part only
    for own in ("sess-a", ""):
        for bad in (".hidden", "a/b", "x" * 10_000_000):
            why = refusal(own, bad, "reset_scene request")
            assert why.startswith("reset_scene request refused: bad session id"), why
            assert len(why) < 200, len(why)


def test_session_folders_are_under_ros_home(ros_home):
    assert session_folders.sessions_root() == ros_home / "pbd" / "sessions"
    folder = session_folders.session_dir("run-1", create=False)
    assert folder == ros_home / "pbd" / "sessions" / "run-1" and not folder.exists()
    assert session_folders.session_dir("run-1").is_dir()
    assert session_folders.state_file("run-1", "world.json") == folder / "world.json"
    assert session_folders.state_file("", "world.json") is None


def test_without_ros_home_the_folder_is_dot_ros_in_home(tmp_path, monkeypatch):
    monkeypatch.delenv("ROS_HOME")
    monkeypatch.setenv("HOME", str(tmp_path))
    assert session_folders.sessions_root() == tmp_path / ".ros" / "pbd" / "sessions"


def test_a_state_file_saves_and_loads(tmp_path):
    state = StateFile(tmp_path / "deep" / "node.json")
    assert state.load() is None
    state.save({"counter": 3, "ids": ["a", "b"]})
    assert StateFile(tmp_path / "deep" / "node.json").load() == {"counter": 3, "ids": ["a", "b"]}


def test_a_save_that_fails_midway_leaves_the_old_document_and_no_temporary(tmp_path):
    path = tmp_path / "node.json"
    state = StateFile(path)
    state.save({"counter": 1})
    before = path.read_bytes()
    # json.dump writes "{"counter": 2, "x": ' and then fails on the object: a crash
    # in the middle of writing.
    with pytest.raises(TypeError):
        state.save({"counter": 2, "x": object()})
    assert path.read_bytes() == before and state.load() == {"counter": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["node.json"]


def test_an_unreadable_or_foreign_state_file_loads_as_none(tmp_path):
    (tmp_path / "broken.json").write_text('{"counter": ')
    (tmp_path / "list.json").write_text("[1, 2]")
    assert StateFile(tmp_path / "broken.json").load() is None
    assert StateFile(tmp_path / "list.json").load() is None


def test_a_document_saved_as_its_json_text_loads_as_the_document(tmp_path):
    for state in (StateFile(tmp_path / "node.json"), StateFile(None)):
        state.save({"counter": 1})
        state.save_encoded('{"answers":{"place":[["r1",{"ok":true}]]},"counter":2}')
        assert state.load() == {"answers": {"place": [["r1", {"ok": True}]]}, "counter": 2}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["node.json"]


def test_a_record_log_keeps_the_newest_records_by_appending_one_line_each(tmp_path):
    path = tmp_path / "deep" / "log.jsonl"
    log = RecordLog(path, kept=3)
    assert log.load() == []
    sizes = []
    for n in range(5):
        log.append({"n": n})
        sizes.append(path.stat().st_size)
    assert path.read_text().splitlines() == [f'{{"n":{n}}}' for n in range(5)]
    assert sizes == [8, 16, 24, 32, 40]          # nothing rewritten: appended
    assert RecordLog(path, kept=3).load() == [{"n": 2}, {"n": 3}, {"n": 4}]
    assert RecordLog(path, kept=10).load() == [{"n": n} for n in range(5)]


def test_a_record_log_is_compacted_to_its_newest_at_twice_the_kept(tmp_path):
    path = tmp_path / "log.jsonl"
    log = RecordLog(path, kept=3)
    lines = []
    for n in range(14):
        log.append({"n": n})
        lines.append(len(path.read_text().splitlines()))
        assert log.load() == [{"n": k} for k in range(max(0, n - 2), n + 1)]
    # 6 lines (2 * kept), then the newest 2 and the new one: 3, and so on.
    assert lines == [1, 2, 3, 4, 5, 6, 3, 4, 5, 6, 3, 4, 5, 6]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.jsonl"]
    # A second writer of the same file (a restarted node) counts the lines it finds.
    again = RecordLog(path, kept=3)
    for n in range(14, 17):
        again.append({"n": n})
    assert path.read_text().splitlines() == [f'{{"n":{n}}}' for n in range(12, 17)]
    assert again.load() == [{"n": 14}, {"n": 15}, {"n": 16}]


def test_a_record_log_skips_a_cut_line_and_starts_the_next_on_its_own(tmp_path):
    path = tmp_path / "log.jsonl"
    path.write_text('{"n":0}\n[1]\n{"n":1}\n{"n":2, "cut')   # a foreign line, a cut one
    log = RecordLog(path, kept=5)
    assert log.load() == [{"n": 0}, {"n": 1}]
    log.append({"n": 3})
    assert RecordLog(path, kept=5).load() == [{"n": 0}, {"n": 1}, {"n": 3}]
    assert path.read_text().endswith('"cut\n{"n":3}\n')


def test_a_record_log_without_a_path_keeps_copies_in_memory_and_refuses_no_room():
    log = RecordLog(None, kept=2)
    record = {"ids": [1]}
    log.append(record)
    record["ids"].append(2)
    log.append({"n": 1})
    log.append({"n": 2})
    assert log.load() == [{"n": 1}, {"n": 2}]
    with pytest.raises(ValueError, match="at least one record"):
        RecordLog(None, kept=0)


def test_without_a_path_the_document_lives_in_memory_as_a_copy():
    state = StateFile(None)
    document = {"ids": [1]}
    state.save(document)
    document["ids"].append(2)
    assert state.load() == {"ids": [1]}
    with pytest.raises(TypeError):
        state.save({"x": object()})
    assert state.load() == {"ids": [1]}


def store_with(session_id: str, count: int, prefix: str = "d") -> DemonstrationStore:
    store = DemonstrationStore(session_folders.session_dir(session_id)
                               / session_folders.LEARNER_STORE)
    for k in range(count):
        store.add(f"{prefix}{k}", ["colour"], [["red"], ["blue"]], [1, 0])
    return store


def set_times(session_id: str, created: str, last_used: str) -> None:
    state = StateFile(session_folders.session_dir(session_id) / session_folders.METADATA)
    state.save({**(state.load() or {}), "created": created, "last_used": last_used})


def test_record_start_keeps_created_and_returns_what_was_recorded_before():
    assert session_folders.record_start("s", task="task1", strategy="exact") == {}
    first = StateFile(session_folders.session_dir("s") / session_folders.METADATA).load()
    assert (first["task"], first["strategy"], first["session"]) == ("task1", "exact", "s")
    set_times("s", "2020-01-01T00:00:00+00:00", "2020-01-01T00:00:00+00:00")
    before = session_folders.record_start("s", task="", strategy="paper")
    assert before["strategy"] == "exact"
    now = StateFile(session_folders.session_dir("s") / session_folders.METADATA).load()
    assert now["created"] == "2020-01-01T00:00:00+00:00"
    assert now["last_used"] > now["created"]
    assert (now["task"], now["strategy"]) == ("task1", "paper")   # "" leaves task as it was


def test_listing_counts_the_demonstrations_reading_only():
    store_with("old", 2).close()
    session_folders.record_start("old", task="task2", strategy="paper")
    live = store_with("new", 3)            # still open: a learner that is running
    session_folders.record_start("new", task="task1", strategy="exact")
    session_folders.session_dir("empty")
    # Times fixed by hand: the order must not depend on how fast this test runs.
    set_times("old", "2020-01-01T00:00:00+00:00", "2020-01-02T00:00:00+00:00")
    set_times("new", "2020-01-03T00:00:00+00:00", "2020-01-04T00:00:00+00:00")
    store_file = session_folders.session_dir("old") / session_folders.LEARNER_STORE
    stored = store_file.read_bytes()
    found = {s.session_id: s for s in session_folders.list_sessions()}
    assert set(found) == {"old", "new", "empty"}
    assert (found["old"].demonstrations, found["new"].demonstrations) == (2, 3)
    assert found["empty"].demonstrations is None and found["empty"].size == 0
    assert (found["new"].task, found["new"].strategy) == ("task1", "exact")
    assert found["old"].created == "2020-01-01T00:00:00+00:00"
    assert found["old"].size >= len(stored) > 0
    assert store_file.read_bytes() == stored           # read-only: not even migrated
    # last used: the recorded start, or a file written later (the store, just now)
    assert found["new"].last_used > "2020-01-04T00:00:00+00:00"
    live.close()


def test_the_order_follows_last_used():
    for name, day in (("a", "05"), ("b", "07"), ("c", "06")):
        set_times(name, "2020-01-01T00:00:00+00:00", f"2099-01-{day}T00:00:00+00:00")
    assert [s.session_id for s in session_folders.list_sessions()] == ["b", "c", "a"]


def test_a_file_that_is_not_a_learner_store_counts_as_none():
    (session_folders.session_dir("odd") / session_folders.LEARNER_STORE).write_text("not sqlite")
    assert session_folders.session_info("odd").demonstrations is None


def test_unknown_sessions_and_removal():
    with pytest.raises(FileNotFoundError, match="no session 'nope'"):
        session_folders.session_info("nope")
    store_with("gone", 1).close()
    assert (session_folders.remove_session("gone")
            == session_folders.session_dir("gone", create=False))
    assert session_folders.list_sessions() == []
    with pytest.raises(FileNotFoundError):
        session_folders.remove_session("gone")


def test_a_session_in_use_is_not_removed_unless_forced():
    live = store_with("busy", 1)          # this process holds the store open
    with pytest.raises(RuntimeError, match=f"in use by process\\(es\\) {os.getpid()}"):
        session_folders.remove_session("busy")
    assert session_folders.session_info("busy").demonstrations == 1
    live.close()
    assert session_folders.processes_using(session_folders.session_dir("busy")) == []
    live = store_with("busy", 0)
    session_folders.remove_session("busy", force=True)
    assert session_folders.list_sessions() == []
    live.close()


def test_the_module_prints_a_new_id_without_a_newline():
    out = subprocess.run([sys.executable, "-m", "pbd_tools.session_folders", "new"],
                         capture_output=True, text=True, check=True)
    assert out.stderr == "" and session_folders.check_session_id(out.stdout) == out.stdout
    bad = subprocess.run([sys.executable, "-m", "pbd_tools.session_folders"], capture_output=True,
                         text=True)
    assert bad.returncode == 2 and "usage" in bad.stderr


def run_pbd(pbd_exe, *args):
    return subprocess.run([pbd_exe, "sessions", *args], capture_output=True, text=True,
                          env=os.environ.copy(), timeout=60)


def test_pbd_sessions_lists_shows_and_removes(pbd_exe, ros_home):
    out = run_pbd(pbd_exe)
    assert out.returncode == 0 and "no sessions in" in out.stdout
    store_with("s-one", 4).close()
    session_folders.record_start("s-one", task="task3", strategy="exact")
    set_times("s-one", "2020-01-01T00:00:00+00:00", "2099-01-01T00:00:00+00:00")
    session_folders.session_dir("s-two")
    out = run_pbd(pbd_exe)
    lines = out.stdout.splitlines()
    assert out.returncode == 0 and lines[0].split()[:3] == ["SESSION", "CREATED", "LAST"]
    first = lines[1].split()
    assert first[0] == "s-one" and first[3:6] == ["task3", "exact", "4"]
    assert lines[2].split()[0] == "s-two"
    data = json.loads(run_pbd(pbd_exe, "--json").stdout)
    assert [d["session"] for d in data] == ["s-one", "s-two"]
    assert data[0]["demonstrations"] == 4 and data[1]["demonstrations"] is None
    shown = run_pbd(pbd_exe, "show", "s-one")
    assert shown.returncode == 0 and "Demonstrations: 4" in shown.stdout
    assert "learner.sqlite3" in shown.stdout and "session:=s-one" in shown.stdout
    assert json.loads(run_pbd(pbd_exe, "show", "s-one", "--json").stdout)["task"] == "task3"
    missing = run_pbd(pbd_exe, "show", "nope")
    assert missing.returncode == 1 and "no session 'nope'" in missing.stderr
    assert run_pbd(pbd_exe, "show").returncode == 2
    assert run_pbd(pbd_exe, "show", "../x").returncode == 1
    live = store_with("s-two", 0)   # a learner of a running graph has it open
    busy = run_pbd(pbd_exe, "rm", "s-two")
    assert busy.returncode == 1 and f"in use by process(es) {os.getpid()}" in busy.stderr
    live.close()
    removed = run_pbd(pbd_exe, "rm", "s-two")
    assert removed.returncode == 0 and not (ros_home / "pbd" / "sessions" / "s-two").exists()
    assert [d["session"] for d in json.loads(run_pbd(pbd_exe, "--json").stdout)] == ["s-one"]


def test_a_record_log_rewrite_keeps_the_lines_as_written_and_parses_one_at_a_time(tmp_path):
    import tracemalloc

    path = tmp_path / "log.jsonl"
    kept = 20
    # Records shaped like the observer's demonstrations: many small objects per line.
    demo = {"instances": [{"block_id": f"b{i}", "values": [f"v{k}" for k in range(30)]}
                          for i in range(20)]}
    lines = [json.dumps(dict(demo, n=n), separators=(",", ":")) for n in range(2 * kept - 2)]
    lines += ['{"n": "by hand", "spaced": true}', "not json", lines[0]]   # 2 * kept records
    path.write_text("".join(line + "\n" for line in lines))
    log = RecordLog(path, kept=kept)
    log.load()
    size = path.stat().st_size
    tracemalloc.start()
    try:
        log.append({"n": 2 * kept})   # the file holds 2 * kept records: rewritten first
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    written = path.read_text().splitlines()
    valid = [line for line in lines if line != "not json"]
    assert written[:-1] == valid[-(kept - 1):] and written[-1] == f'{{"n":{2 * kept}}}'
    assert '{"n": "by hand", "spaced": true}' in written   # as written, not re-encoded
    # The lines it keeps, not every record built at once (about 12x the file's size).
    assert peak < 2 * size, (peak, size)


def make_old(session_id: str, days: float) -> None:
    """Give a session a last use ``days`` ago: its recorded start and every file's time."""
    import datetime
    when = datetime.datetime.now(datetime.timezone.utc) - datetime.timedelta(days=days)
    set_times(session_id, when.isoformat(timespec="seconds"), when.isoformat(timespec="seconds"))
    folder = session_folders.session_dir(session_id)
    for path in [folder, *folder.rglob("*")]:
        os.utime(path, (when.timestamp(), when.timestamp()))


def test_pbd_sessions_prune_by_count_and_age_never_one_in_use(pbd_exe, ros_home):
    for name, days in (("s-new", 0.1), ("s-week", 8), ("s-month", 30)):
        store_with(name, 1).close()
        make_old(name, days)
    busy = store_with("s-busy", 1)          # this process holds its store open
    make_old("s-busy", 60)

    listed = run_pbd(pbd_exe, "--prune", "--older-than", "7d", "--dry-run")
    assert listed.returncode == 0, listed.stderr
    assert [line.split()[:3] for line in listed.stdout.splitlines()] == [
        ["would", "remove", "s-week"], ["would", "remove", "s-month"],
        ["kept", "s-busy:", "in"]], listed.stdout
    assert f"in use by process(es) {os.getpid()}" in listed.stdout
    assert len(session_folders.list_sessions()) == 4            # a dry run removes nothing

    pruned = run_pbd(pbd_exe, "--prune", "--keep", "2")
    assert pruned.returncode == 0, pruned.stderr
    assert "removed s-month" in pruned.stdout and "kept s-busy" in pruned.stdout
    assert [s.session_id for s in session_folders.list_sessions()] == [
        "s-new", "s-week", "s-busy"]
    aged = run_pbd(pbd_exe, "--prune", "--older-than", "7d", "--json")
    assert aged.returncode == 0, aged.stderr
    report = json.loads(aged.stdout)
    assert [s["session"] for s in report["removed"]] == ["s-week"]
    assert [s["session"] for s in report["in_use"]] == ["s-busy"]
    busy.close()   # closing writes the store: s-busy was just used
    assert {s.session_id for s in session_folders.list_sessions()} == {"s-new", "s-busy"}
    for args, message in ((["--prune"], "--prune needs --keep N and/or --older-than AGE"),
                          (["--prune", "--older-than", "soon"], "bad age 'soon'"),
                          (["--keep", "1"], "go with --prune")):
        refused = run_pbd(pbd_exe, *args)
        assert refused.returncode == 2 and message in refused.stderr, refused.stderr
    assert len(session_folders.list_sessions()) == 2
