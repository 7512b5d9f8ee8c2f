from course_pkg.progress import progress


def test_in_the_book_a_bar_prints_only_its_final_line(monkeypatch, capsys):
    monkeypatch.setenv("COURSE_BOOK", "1")
    assert sum(progress(range(500), desc="runs")) == sum(range(500))
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "runs: 100%" in err and "500/500" in err


def test_transient_bars_print_nothing_in_the_book(monkeypatch, capsys):
    monkeypatch.setenv("COURSE_BOOK", "1")
    list(progress(range(10), leave=False))
    assert capsys.readouterr().err == ""


def test_outside_the_book_it_is_tqdm(monkeypatch):
    monkeypatch.delenv("COURSE_BOOK", raising=False)
    bar = progress(total=3)
    assert type(bar).__module__.startswith("tqdm")
    bar.close()
