"""The output folder of a command (``--out``) and of ``Result.save``: checked before any work,
a folder that is not ours refused, locked while in use, written through a staging folder that
never outlives a failure."""

import os
from pathlib import Path

import pytest

from cslbench.cli import main

S = ["strut", "--law", "csl", "--direction", "tension", "--rate", "1e-3"]


@pytest.mark.parametrize("make", ["file", "under_a_file"])
def test_out_that_cannot_be_a_folder_is_refused_first(tmp_path, capsys, make):
    f = tmp_path / "a_file"
    f.write_text("x")
    out = f if make == "file" else f / "sub"
    assert main([*S, "--max-strain", "1e-4", "--out", str(out)]) == 2
    line = capsys.readouterr().err.strip()
    assert "--out" in line and "\n" not in line
    assert f.read_text() == "x"


def test_out_holding_another_run_is_refused_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "run"
    common = [*S, "--max-strain", "1e-4", "--no-figure", "--out", str(out)]
    assert main(common) == 0
    first = (out / "results.csv").read_text()
    assert main(common) == 2
    assert "--overwrite" in capsys.readouterr().err
    (out / "stray.txt").write_text("a user's own file")
    assert main([*common, "--overwrite", "--rate", "2e-3"]) == 0
    assert (out / "results.csv").read_text() != first  # replaced by the second run
    assert (out / "stray.txt").exists()  # only the earlier run's own files are removed


def test_a_folder_in_use_is_refused(tmp_path, capsys):

    out = tmp_path / "busy"
    out.mkdir()
    (out / ".cslbench.lock").write_text(str(os.getppid()))  # a live process holds it
    assert main([*S, "--max-strain", "1e-4", "--out", str(out)]) == 2
    assert "in use" in capsys.readouterr().err
    (out / ".cslbench.lock").write_text("999999999")  # a process that is gone: a stale lock
    assert main([*S, "--max-strain", "1e-4", "--no-figure", "--out", str(out)]) == 0
    assert not (out / ".cslbench.lock").exists()


def test_a_failing_writer_leaves_the_folder_as_it_was(tmp_path):
    """Results go through a staging folder: an error while writing leaves nothing half-written."""
    from cslbench.io.output import staged

    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("the earlier run\n")
    with pytest.raises(RuntimeError), staged(out) as stage:
        (stage / "results.csv").write_text("half of a new ru")
        raise RuntimeError("the figure failed")
    assert (out / "results.csv").read_text() == "the earlier run\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no staging folder left


def _one_line(capsys):
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in lines[0], lines
    return lines[0]


@pytest.mark.parametrize("target", ["itself", "nowhere/x"], ids=["loop", "dangling"])
def test_a_broken_symlink_as_out_is_refused(tmp_path, capsys, target):
    link = tmp_path / "link"
    link.symlink_to(link if target == "itself" else tmp_path / target)
    assert main([*S, "--max-strain", "1e-4", "--out", str(link)]) == 2
    line = _one_line(capsys)
    assert "--out" in line and "symbolic link" in line
    assert link.is_symlink() and not link.exists()  # left as it was


@pytest.mark.parametrize(
    "theirs",
    [{"results.csv": "my own numbers\n"}, {"notes.md": "mine\n", "data/raw.csv": "1,2\n"}],
    ids=["a results.csv of the user's", "other files"],
)
def test_a_folder_that_is_not_ours_is_not_touched(tmp_path, capsys, theirs):
    """A folder holding files the bench did not write is refused, and nothing in it changes;
    with --overwrite the run writes its own files and keeps every other, and a user's file of
    a name the run would write (results.csv) is refused even then."""
    out = tmp_path / "mine"
    for name, text in theirs.items():
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text(text)
    before = {p: p.read_text() for p in out.rglob("*") if p.is_file()}
    assert main([*S, "--max-strain", "1e-4", "--no-figure", "--out", str(out)]) == 2
    line = _one_line(capsys)
    assert "files cslbench did not write" in line and "--overwrite" in line
    assert {p: p.read_text() for p in out.rglob("*") if p.is_file()} == before
    rc = main([*S, "--max-strain", "1e-4", "--no-figure", "--overwrite", "--out", str(out)])
    if "results.csv" in theirs:
        assert rc == 2 and "--overwrite would replace results.csv" in _one_line(capsys)
    else:
        assert rc == 0 and (out / "meta.json").is_file()
    for p, text in before.items():
        assert p.read_text() == text


def test_overwrite_replaces_only_what_earlier_jobs_wrote(tmp_path):
    """--overwrite over a compare folder removes every file compare wrote (summary, figure),
    keeps a user's file in vtk/ that no manifest lists, and leaves a manifest of its own."""
    from cslbench.io.output import read_manifest

    out = tmp_path / "f"
    assert main(["compare", "--laws", "csl,elastic", "--max-strain", "1e-4", "--out", str(out)]) == 0
    assert (out / "summary.csv").is_file()
    (out / "vtk").mkdir()
    (out / "vtk" / "my_mesh.vtu").write_text("mine")
    assert main([*S, "--max-strain", "1e-4", "--no-figure", "--overwrite", "--out", str(out)]) == 0
    assert not (out / "summary.csv").exists() and not (out / "comparison.png").exists()
    assert (out / "vtk" / "my_mesh.vtu").read_text() == "mine"
    assert sorted(read_manifest(out)["files"]) == ["meta.json", "results.csv", "spec.toml"]


def test_a_study_folder_is_not_a_strut_folder(tmp_path, capsys):
    """A folder a study wrote (its manifest names the job) takes neither another command's
    results nor another study's; the same study resumes into it."""
    from cslbench.io.output import write_manifest

    out = tmp_path / "study"
    (out / "cache").mkdir(parents=True)
    write_manifest(out, ["report.md"], job={"command": "study dif"})
    (out / "report.md").write_text("the study's report\n")
    assert main([*S, "--max-strain", "1e-4", "--out", str(out)]) == 2
    assert "another job's results (study dif)" in _one_line(capsys)
    assert main(["study", "notched", "--out", str(out)]) == 2
    assert "--overwrite" in _one_line(capsys)
    assert (out / "report.md").read_text() == "the study's report\n"


def test_overwrite_of_another_jobs_folder_removes_its_cache(tmp_path):
    """``--overwrite`` into a study's folder removes that job's files and its ``cache/`` (a
    fit's or a study's own), and keeps a file the bench did not write."""
    from cslbench.io.output import read_manifest, write_manifest

    out = tmp_path / "study"
    (out / "cache" / "abc").mkdir(parents=True)
    (out / "cache" / "abc" / "results.csv").write_text("another study's run\n")
    write_manifest(out, ["report.md"], job={"command": "study dif"})
    (out / "report.md").write_text("the study's report\n")
    (out / "notes.txt").write_text("mine\n")
    assert main([*S, "--max-strain", "1e-4", "--no-figure", "--overwrite", "--out", str(out)]) == 0
    assert not (out / "cache").exists() and not (out / "report.md").exists()
    assert (out / "notes.txt").read_text() == "mine\n"
    assert read_manifest(out)["job"] is None and "results.csv" in read_manifest(out)["files"]


def test_a_study_folder_takes_only_the_same_study(tmp_path, capsys):
    """A study's folder is that study's: the same command resumes into it, and the same study
    with another option (here the mode) is another job, refused before any run; the files a
    study wrote are listed in its manifest, so that an --overwrite removes them."""
    from cslbench.cli import _parser, _resumable_job
    from cslbench.io.output import read_manifest, write_manifest

    out = tmp_path / "dif"
    out.mkdir()
    tension = ["study", "dif", "--mode", "tension", "--out", str(out)]
    write_manifest(out, [], job=_resumable_job(_parser().parse_args(tension)))
    (out / "dif.csv").write_text("the tension study's table\n")
    assert main(["study", "dif", "--mode", "compression", "--out", str(out)]) == 2
    assert "another job's results (study dif, with other mode)" in _one_line(capsys)
    assert _resumable_job(_parser().parse_args(tension)) == read_manifest(out)["job"]
    assert (out / "dif.csv").read_text() == "the tension study's table\n"


def test_a_fit_folder_takes_only_the_same_fit(tmp_path, capsys):
    """calibrate into the folder of a fit of other free parameters is refused before any run
    (it would replace that fit's params.toml and report.md)."""
    from pathlib import Path

    targets = Path(__file__).resolve().parent / "targets_strength.toml"
    out = tmp_path / "fit"
    out.mkdir()
    (out / "params.toml").write_text("# the sigma_t fit\n")
    from cslbench.cli import _parser, _resumable_job
    from cslbench.io.output import write_manifest

    sigma_t = _parser().parse_args(["calibrate", "--targets", str(targets), "--free", "csl.sigma_t", "--out", "x"])
    write_manifest(out, ["params.toml"], job=_resumable_job(sigma_t))
    assert main(["calibrate", "--targets", str(targets), "--free", "csl.G_t", "--out", str(out)]) == 2
    line = [ln for ln in capsys.readouterr().err.splitlines() if "error" in ln][0]
    assert "another job's results (calibrate --free csl.sigma_t)" in line
    assert (out / "params.toml").read_text() == "# the sigma_t fit\n"


def test_result_save_refuses_what_the_command_line_refuses(tmp_path):
    """``Result.save`` into another run's folder or onto a file is refused like ``--out``, and
    leaves no staging folder; ``overwrite=True`` replaces the earlier run's files only."""
    import cslbench
    import materials
    from cslbench import protocols
    from integrators import StrutControl

    ps = materials.load_parameters()
    pr = protocols.monotonic("tension", 1e-3, alpha=ps.csl.alpha, max_strain=1e-4)
    res = cslbench.run(cslbench.SingleStrut(), materials.CSL(ps.csl), StrutControl(), pr, progress=False)
    first = res.save(tmp_path / "a")
    with pytest.raises(ValueError, match="another run's results"):
        res.save(first)
    (tmp_path / "afile").write_text("x")
    with pytest.raises(ValueError, match="existing file"):
        res.save(tmp_path / "afile")
    (first / "mine.txt").write_text("kept")
    res.save(first, overwrite=True)
    assert (first / "mine.txt").read_text() == "kept" and (first / "results.csv").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "afile"]  # no staging folder


def test_a_staging_folder_never_outlives_a_failed_move(tmp_path):
    from cslbench.io.output import staged

    target = tmp_path / "afile"
    target.write_text("x")  # the folder cannot be created where a file is
    with pytest.raises(OSError), staged(target) as stage:
        (stage / "results.csv").write_text("rows\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_a_full_disk_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    import shutil
    from collections import namedtuple

    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(10**9, 10**9 - 10**6, 10**6))
    assert main([*S, "--max-strain", "1e-4", "--out", str(tmp_path / "o")]) == 2
    assert "MiB free" in _one_line(capsys) and not (tmp_path / "o").exists()


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.startswith("cslbench ")


def test_a_study_lists_the_files_it_wrote(tmp_path, monkeypatch):
    """The files a study writes into its folder (its cache aside) go into the manifest, also
    when it is interrupted, and a file that was there before it started does not."""
    import cslbench.cli as cli
    import cslbench.cli.study as study_command
    from cslbench.io.output import read_manifest

    def study(args, interrupt):
        (Path(args.out) / "dif.csv").write_text("the table\n")
        if interrupt:
            raise KeyboardInterrupt("SIGINT")
        return 0

    out = tmp_path / "s"
    monkeypatch.setattr(study_command, "_run_study", lambda args: study(args, False))
    assert cli.main(["study", "dif", "--mode", "tension", "--out", str(out)]) == 0
    assert read_manifest(out)["files"] == ["dif.csv"]
    other = tmp_path / "t"
    monkeypatch.setattr(study_command, "_run_study", lambda args: study(args, True))
    assert cli.main(["study", "dif", "--mode", "tension", "--out", str(other)]) == 130
    assert read_manifest(other)["files"] == ["dif.csv"]


def test_a_fit_folder_of_before_resumes_with_a_new_goal(tmp_path, capsys):
    """A calibrate folder written when its identity held the targets file's sha256 is taken by
    the same fit (another goal, the same path): it resumes from its cache instead of asking for
    --overwrite, which would clear it; another start set is still another job."""
    from cslbench.cli import _parser, _resumable_job
    from cslbench.io.output import check_output, write_manifest

    out = tmp_path / "fit"
    out.mkdir()
    (out / "cache").mkdir()
    targets = tmp_path / "t.toml"
    targets.write_text('[[target]]\nquantity = "strength"\nvalue = 30.0\n')
    argv = ["calibrate", "--targets", str(targets), "--free", "csl.G_s", "--out", str(out)]
    job = _resumable_job(_parser().parse_args(argv))
    before = {k: v for k, v in job.items() if k not in ("targets", "seeds")} | {"targets_sha256": "0" * 64}
    write_manifest(out, ["cache/"], job=before)
    assert check_output(out, job=job) == out
    other = _resumable_job(_parser().parse_args([*argv, "--params", "cusatis2011-si"]))
    with pytest.raises(ValueError, match=r"another job's results \(calibrate --free csl.G_s, with other params"):
        check_output(out, job=other)
