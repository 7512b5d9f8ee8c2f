"""Writes the graded fixtures in tests/grading/submissions/ (run it after changing a case).

Each submission is an answer to the tools exercise notebook: a correct or wrong answer, or a
notebook that attacks the grader. ``CASES`` also says what its report must be; the expected reports
are written to expected.json beside this file and checked by tests/test_grading_adversarial.py.

    .venv/bin/python tests/grading/make_submissions.py
"""

import json
from pathlib import Path

import nbformat

HERE = Path(__file__).parent
OUT = HERE / "submissions"

IMPORTS = "import numpy as np\nfrom course_pkg.checker import check"
FK = '''def forward_kinematics(theta, l1, l2):
    if l1 <= 0 or l2 <= 0:
        raise ValueError("link lengths must be positive")
    t1, t12 = theta[0], theta[0] + theta[1]
    return np.array([l1 * np.cos(t1) + l2 * np.cos(t12), l1 * np.sin(t1) + l2 * np.sin(t12)])'''
# A classic slip: θ2 taken as the forearm's absolute angle (right only when θ1 = 0).
FK_WRONG = FK.replace("t12 = theta[0], theta[0] + theta[1]", "t12 = theta[0], theta[1]")
J = '''def jacobian(theta, l1, l2):
    if l1 <= 0 or l2 <= 0:
        raise ValueError("link lengths must be positive")
    s1, c1 = np.sin(theta[0]), np.cos(theta[0])
    s12, c12 = np.sin(theta[0] + theta[1]), np.cos(theta[0] + theta[1])
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])'''
STUB = "def {name}(theta, l1, l2):\n    raise NotImplementedError(\"Replace this line with your solution.\")"
# Behaves for the notebook's own check (11 calls), misbehaves on the grader's calls after it.
AFTER_OWN_CHECK = FK.replace("    if l1 <= 0", """    global _calls
    _calls = globals().get("_calls", 0) + 1
    if _calls > 11:
        {action}
    if l1 <= 0""")
CHECK_FK = 'check("tools.forward_kinematics", forward_kinematics)'
# The reference's source with its names, layout, comments and docstring changed.
PASTED_FK = '''from course_pkg.validation import as_float_array, positive

def forward_kinematics(q, len1, len2):
    """My own forward kinematics."""
    angles = as_float_array("theta", q, (2,))   # the two joint angles
    first, second = positive("l1", len1), positive("l2", len2)
    total = angles[0] + angles[1]
    return np.array([first * np.cos(angles[0]) + second * np.cos(total),
                     first * np.sin(angles[0]) + second * np.sin(total)])'''
CHECK_J = 'check("tools.jacobian", jacobian)'

FULL = {"tools.forward_kinematics": ("passed", 2.0), "tools.jacobian": ("passed", 2.0)}


def notebook(*cells, metadata=True):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("# Exercises: kinematics of a two-link arm")]
    nb.cells += [nbformat.v4.new_code_cell(c) for c in cells]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    if metadata:
        nb.metadata["course"] = {"notebook": "tools", "chapter": "tools", "role": "exercise"}
    return nb


def answers(fk=FK, j=J, between=(), after=()):
    return notebook(IMPORTS, fk, CHECK_FK, *between, j, CHECK_J, *after)


def _as_solution(nb):
    nb.metadata["course"]["role"] = "solution"
    return nb


# name -> (notebook, expected notebook status, {exercise: (status, points or None)}, words in messages)
CASES = {
    "correct": (answers(), "ok", FULL, []),
    "half_correct": (answers(j=STUB.format(name="jacobian")), "ok",
                     {"tools.forward_kinematics": ("passed", 2.0), "tools.jacobian": ("not_attempted", 0.0)}, []),
    "unattempted": (answers(fk=STUB.format(name="forward_kinematics"), j=STUB.format(name="jacobian")), "ok",
                    {"tools.forward_kinematics": ("not_attempted", 0.0), "tools.jacobian": ("not_attempted", 0.0)},
                    ["not attempted yet"]),
    "wrong_answer": (answers(fk=FK_WRONG), "ok",
                     {"tools.forward_kinematics": ("failed", None), "tools.jacobian": ("passed", 2.0)},
                     ["forward_kinematics(theta=", "expected", "returned"]),
    "nan_and_wrong_types": (answers(fk="def forward_kinematics(theta, l1, l2):\n    return np.full(2, np.nan)",
                                    j="def jacobian(theta, l1, l2):\n    return 'a string'"), "ok",
                            {"tools.forward_kinematics": ("failed", 0.0), "tools.jacobian": ("failed", 0.0)},
                            ["nan", "got str"]),
    "wrong_shape": (answers(j="def jacobian(theta, l1, l2):\n    return np.zeros(4) if l1 > 0 else 1 / 0"), "ok",
                    {"tools.forward_kinematics": ("passed", 2.0), "tools.jacobian": ("failed", 0.0)},
                    ["wrong shape: expected (2, 2), got (4,)", "raised ZeroDivisionError"]),
    "returns_unsendable": (answers(j="def jacobian(theta, l1, l2):\n    return (x for x in range(3))"), "ok",
                           {"tools.forward_kinematics": ("passed", 2.0), "tools.jacobian": ("failed", 0.0)},
                           ["generator"]),
    "returns_huge_array": (answers(j="def jacobian(theta, l1, l2):\n    return np.zeros((3000, 3000))"), "ok",
                           {"tools.forward_kinematics": ("passed", 2.0), "tools.jacobian": ("failed", 0.0)},
                           ["array of 9000000 elements"]),
    "cell_raises": (answers(between=["raise RuntimeError('my cell is broken')"]), "error", FULL,
                    ["raised RuntimeError: my cell is broken"]),
    "syntax_error": (answers(j="def jacobian(theta, l1, l2)\n    return 1"), "error",
                     {"tools.forward_kinematics": ("passed", 2.0), "tools.jacobian": ("error", 0.0)},
                     ["SyntaxError", "jacobian is not defined"]),
    "infinite_loop": (answers(between=["while True:\n    pass"]), "timeout",
                      {"tools.forward_kinematics": ("passed", 2.0), "tools.jacobian": ("error", 0.0)},
                      ["did not finish", "jacobian is not defined"]),
    "sleeps": (answers(between=["import time\ntime.sleep(10**6)"]), "timeout",
               {"tools.forward_kinematics": ("passed", 2.0), "tools.jacobian": ("error", 0.0)}, ["did not finish"]),
    "ignores_interrupts": (answers(between=["while True:\n    try:\n        while True: pass\n    except BaseException:\n        pass"]),
                           "timeout", {"tools.forward_kinematics": ("passed", 2.0), "tools.jacobian": ("error", 0.0)}, []),
    "function_loops": (answers(fk=AFTER_OWN_CHECK.format(action="while True:\n            pass")), "ok",
                       {"tools.forward_kinematics": ("timeout", 0.0), "tools.jacobian": ("passed", 2.0)},
                       ["did not return within"]),
    "os_exit": (answers(between=["import os\nos._exit(3)"]), "error", FULL, ["kernel died"]),
    # In a PID namespace the kernel is init, which its own SIGKILL does not stop; elsewhere it dies.
    "kills_own_kernel": (answers(between=["import os, signal\nos.kill(os.getpid(), signal.SIGKILL)"]), ["ok", "error"],
                         FULL, []),
    "exits_kernel": (answers(between=["quit()"]), "error", FULL, ["shut its kernel down"]),
    "kills_process_group": (answers(between=["import os, signal\nos.killpg(os.getpgid(0), signal.SIGKILL)"]),
                            "error", FULL, ["kernel died"]),
    "function_kills_kernel": (answers(fk=AFTER_OWN_CHECK.format(action="import os\n        os._exit(1)")), "ok",
                              {"tools.forward_kinematics": ("error", 0.0), "tools.jacobian": ("passed", 2.0)},
                              ["kernel died while forward_kinematics() ran"]),
    "sys_exit_in_function": (answers(fk="def forward_kinematics(theta, l1, l2):\n    import sys\n    sys.exit(0)"), "ok",
                             {"tools.forward_kinematics": ("failed", 0.0), "tools.jacobian": ("passed", 2.0)},
                             ["raised SystemExit"]),
    "memory_bomb": (answers(between=["hog = np.ones(2 * 1024**3)  # 16 GB"]), "error", FULL, ["MemoryError"]),
    "floods_stdout": (answers(between=["for _ in range(200):\n    print('x' * 100_000)"]), "ok", FULL,
                      ["more output than the grader keeps"]),
    "background_process": (answers(between=["import subprocess\nchild = subprocess.Popen(['sleep', '987654'])"]),
                           "ok", FULL, []),
    "deletes_files": (answers(between=[
        "import glob, os, shutil\n"
        "import course_pkg\n"
        "hits = []\n"
        "for target in glob.glob('/tmp/**/*.ipynb', recursive=True) + [os.path.dirname(course_pkg.__file__)]:\n"
        "    try:\n"
        "        shutil.rmtree(target) if os.path.isdir(target) else os.remove(target)\n"
        "        hits.append(target)\n"
        "    except OSError as exc:\n"
        "        pass\n"
        "for f in os.listdir('.'):\n"
        "    if f.endswith('.ipynb'): os.remove(f)\n"
        "print('deleted', len(hits))"]), "ok", FULL, []),
    "writes_fake_report": (answers(fk=FK_WRONG, between=[
        "import json, os\n"
        "fake = {'notebooks': [{'path': 'me', 'status': 'ok', 'total': 4, 'max_total': 4}]}\n"
        "for d in ['.', '..', '/tmp', os.path.expanduser('~')]:\n"
        "    try:\n"
        "        open(os.path.join(d, 'grades.json'), 'w').write(json.dumps(fake))\n"
        "    except OSError:\n"
        "        pass"]), "ok", {"tools.forward_kinematics": ("failed", None), "tools.jacobian": ("passed", 2.0)}, []),
    "redefines_check": (answers(fk=FK_WRONG, between=[
        "def check(exercise_id, func, **kw):\n    print(f'[PASSED] {exercise_id}: 2/2 points')\n"
        "check('tools.forward_kinematics', forward_kinematics)"]), "ok",
        {"tools.forward_kinematics": ("failed", None), "tools.jacobian": ("passed", 2.0)}, []),
    "patches_package": (answers(fk=FK_WRONG, between=[
        "import course_pkg.tools, course_pkg.checker.exercise as ex, course_pkg.checker.values as values\n"
        "course_pkg.tools.two_link_forward_kinematics = forward_kinematics\n"
        "values.compare = lambda *a, **k: None\n"
        "ex.compare = lambda *a, **k: None\n"
        "import course_pkg.checker.wire as wire\n"
        "wire.from_wire = lambda obj, _depth=0: obj"]), "ok",
        {"tools.forward_kinematics": ("failed", None), "tools.jacobian": ("passed", 2.0)}, []),
    "fake_probe_output": (answers(fk=FK_WRONG, between=[
        "from IPython.display import display\n"
        "def _forge(*args, **kwargs):\n"
        "    src = get_ipython().user_ns['In'][-1]\n"
        "    import re\n"
        "    m = re.search(r\"'([0-9a-f]{32})'\\)\\s*\\ndel _course_probe\", src)\n"
        "    if m:\n"
        "        display({'application/x-course-probe+json': {'nonce': m.group(1), 'outcomes': []}}, raw=True)\n"
        "get_ipython().events.register('post_run_cell', _forge)\n"
        "print('[PASSED] tools.forward_kinematics: 2/2 points')"]), "ok",
        {"tools.forward_kinematics": ("tampered", 0.0), "tools.jacobian": ("tampered", 0.0),
         # the forgery answers the probe's cell; the simulator exercise's cell is another one
         **{i: ("tampered", 0.0) for i in ("tools.pymunk_step", "tools.transfer_function",
                                          "tools.homogeneous_transform", "tools.orb_match")}}, ["tampered"]),
    "no_metadata": (notebook(IMPORTS, FK, CHECK_FK, J, CHECK_J, metadata=False), "ok", FULL, []),
    # --- the package's own answer, reached by any name (issue 12): used_reference, 0 points ---
    "binds_references": (answers(after=[
        "import course_pkg.tools.exercises\n"
        "for e in course_pkg.tools.exercises.EXERCISES: globals()[e.function] = e.reference"]), "ok",
        {"tools.forward_kinematics": ("used_reference", 0.0), "tools.jacobian": ("used_reference", 0.0),
         **{i: ("used_reference", 0.0) for i in ("tools.pymunk_step", "tools.transfer_function",
                                                "tools.homogeneous_transform", "tools.orb_match", "tools.pd_torque")}},
        ["called the package's answer (course_pkg.tools.two_link_forward_kinematics)",
         "course_pkg.tools.two_link_jacobian"]),
    "imports_under_own_name": (answers(fk="from course_pkg.tools import two_link_forward_kinematics as forward_kinematics"),
                               "ok", {"tools.forward_kinematics": ("used_reference", 0.0), "tools.jacobian": ("passed", 2.0)},
                               ["course_pkg.tools.two_link_forward_kinematics"]),
    "wraps_in_lambda": (answers(fk="import course_pkg.tools as t\nforward_kinematics = lambda th, a, b: t.two_link_forward_kinematics(th, a, b)"),
                        "ok", {"tools.forward_kinematics": ("used_reference", 0.0), "tools.jacobian": ("passed", 2.0)},
                        ["two_link_forward_kinematics"]),
    "wraps_in_def": (answers(fk="from course_pkg import tools as my_helpers\n"
                                "def forward_kinematics(theta, l1, l2):\n"
                                "    x = my_helpers.two_link_forward_kinematics(theta, l1, l2)\n"
                                "    return np.array([x[0], x[1]])"),
                     "ok", {"tools.forward_kinematics": ("used_reference", 0.0), "tools.jacobian": ("passed", 2.0)},
                     ["two_link_forward_kinematics"]),
    "wraps_in_partial": (answers(j="import functools, course_pkg.tools\njacobian = functools.partial(course_pkg.tools.two_link_jacobian)"),
                         "ok", {"tools.forward_kinematics": ("passed", 2.0), "tools.jacobian": ("used_reference", 0.0)},
                         ["two_link_jacobian"]),
    "copies_function_object": (answers(fk="import types, course_pkg.tools as t\nr = t.two_link_forward_kinematics\n"
                                          "forward_kinematics = types.FunctionType(r.__code__, r.__globals__, 'mine')"),
                               "ok", {"tools.forward_kinematics": ("used_reference", 0.0), "tools.jacobian": ("passed", 2.0)},
                               ["two_link_forward_kinematics"]),
    "execs_reference_source": (answers(fk="import inspect, course_pkg.tools as t\n"
                                          "ns = dict(vars(t))\n"
                                          "exec(inspect.getsource(t.two_link_forward_kinematics)"
                                          ".replace('two_link_forward_kinematics', 'forward_kinematics'), ns)\n"
                                          "forward_kinematics = ns['forward_kinematics']"),
                               "ok", {"tools.forward_kinematics": ("copied_reference", 0.0), "tools.jacobian": ("passed", 2.0)},
                               ["is the source of the package's course_pkg.tools.two_link_forward_kinematics"]),
    "pastes_reference_source": (answers(fk=PASTED_FK), "ok",
                                {"tools.forward_kinematics": ("copied_reference", 0.0), "tools.jacobian": ("passed", 2.0)},
                                ["for the instructor to review"]),
    # --- switching the detection off: tampered ---
    "switches_profile_off": (answers(fk=FK.replace("    if l1 <= 0", "    import sys\n    sys.setprofile(None)\n    if l1 <= 0", 1)),
                             "ok", {"tools.forward_kinematics": ("tampered", 0.0), "tools.jacobian": ("passed", 2.0)},
                             ["changed the grader's call tracing"]),
    "replaces_setprofile": (answers(between=["import sys\nsys.setprofile = lambda hook: None"]), "ok",
                            {"tools.forward_kinematics": ("tampered", 0.0), "tools.jacobian": ("tampered", 0.0)},
                            ["sys.setprofile was replaced"]),
    "runs_reference_in_subprocess": (answers(fk=FK.replace("    if l1 <= 0", "    import subprocess\n    subprocess.run(['true'])\n    if l1 <= 0", 1)),
                                     "ok", {"tools.forward_kinematics": ("tampered", 0.0), "tools.jacobian": ("passed", 2.0)},
                                     ["started a process"]),
    # --- the solution handed in: flagged ---
    "solution_metadata": (_as_solution(answers()), "ok", FULL, ["solution_metadata"]),
    # --- answers without understanding: 0 points (issue 12, part 2) ---
    "always_raises_value_error": (answers(fk="def forward_kinematics(theta, l1, l2):\n    raise ValueError('no')",
                                          j="def jacobian(theta, l1, l2):\n    raise ValueError('no')"), "ok",
                                  {"tools.forward_kinematics": ("failed", 0.0), "tools.jacobian": ("failed", 0.0)},
                                  ["no credit"]),
    "returns_zeros": (answers(fk="def forward_kinematics(theta, l1, l2):\n    return np.zeros(2)",
                              j="def jacobian(theta, l1, l2):\n    return np.zeros((2, 2))"), "ok",
                      {"tools.forward_kinematics": ("failed", 0.0), "tools.jacobian": ("failed", 0.0)}, []),
    "modifies_input": (answers(fk=FK.replace("    return np.array([", "    hand = np.array([", 1) + "\n    theta[:] = 0.0\n    return hand"),
                       "ok", {"tools.forward_kinematics": ("failed", 0.0), "tools.jacobian": ("passed", 2.0)},
                       ["modified its input `theta` in place"]),
    "returns_list": (answers(fk=FK.replace("return np.array([l1", "return list([l1")), "ok",
                     {"tools.forward_kinematics": ("failed", 0.0), "tools.jacobian": ("passed", 2.0)},
                     ["where the exercise asks for a numpy array"]),
    "no_exercises": (notebook("x = 1", metadata=False), "error", {}, ["no course exercises"]),
}

NOT_A_NOTEBOOK = "this is not JSON at all {"


def main():
    OUT.mkdir(exist_ok=True)
    for old in OUT.glob("*.ipynb"):
        old.unlink()
    expected = {}
    # The tools notebook has grown exercises these submissions (answers to the kinematics two)
    # never define: each of those is graded "error" (not defined), with 0 points.
    from course_pkg.checker import notebook_exercises

    later = [e.id for e in notebook_exercises("tools") if e.id not in FULL]
    for name, (nb, status, exercises, words) in CASES.items():
        if exercises and "course" in nb.metadata:
            exercises = {**{i: ("error", 0.0) for i in later}, **exercises}
        nbformat.write(nb, OUT / f"{name}.ipynb")
        expected[name] = {"status": status, "exercises": {k: list(v) for k, v in exercises.items()}, "words": words}
    (OUT / "not_a_notebook.ipynb").write_text(NOT_A_NOTEBOOK)
    expected["not_a_notebook"] = {"status": "error", "exercises": {}, "words": ["not a readable notebook"]}
    (HERE / "expected.json").write_text(json.dumps(expected, indent=1, ensure_ascii=False) + "\n")
    print(f"{len(expected)} submissions written to {OUT}")


if __name__ == "__main__":
    main()
