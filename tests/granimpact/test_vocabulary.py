"""One vocabulary: every verb's flags are the vocabulary's, with the functions' defaults."""

from __future__ import annotations

import argparse

import pytest

from granimpact import cli
from granimpact.options import REQUIRED, VOCABULARY, defaults_of


def _verbs():
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


VERBS = _verbs()


def test_every_flag_of_every_verb_is_in_the_vocabulary():
    for name, p in VERBS.items():
        for action in p._actions:
            for flag in action.option_strings:
                if flag in ("-h", "--help"):
                    continue
                assert flag in VOCABULARY, f"granimpact {name} {flag} is spelled outside it"
                assert action.dest == VOCABULARY[flag].dest


def test_each_keyword_has_one_spelling():
    by_dest = {}
    for flag, opt in VOCABULARY.items():
        assert by_dest.setdefault(opt.dest, flag) == flag, f"{opt.dest}: two flags"


@pytest.mark.parametrize("verb", sorted(VERBS))
def test_defaults_are_the_functions(verb):
    p = VERBS[verb]
    # parsing nothing but what is required sets nothing else: the function's default applies
    required = [a for a in p._actions if a.required and a.option_strings]
    argv = []
    for a in required:
        argv += [a.option_strings[0], "1" if a.type in (float, int) else "x"]
    positionals = [a for a in p._actions if not a.option_strings and a.dest != "help"]
    argv += ["x"] * len(positionals)
    args = p.parse_args(argv)
    given = {a.dest for a in required}
    for opt in args._options:
        if opt.dest not in given:
            assert not hasattr(args, opt.dest), f"{verb} {opt.flag} sets a default of its own"
    # and --help shows that default, in the flag's unit
    target_defaults = {}
    for t in args._targets:
        target_defaults.update({k: v for k, v in defaults_of(t).items()
                                if k not in target_defaults})
    for a in p._actions:
        opt = VOCABULARY.get(a.option_strings[0]) if a.option_strings else None
        if opt is None or opt.switch is not None or a.required:
            continue
        default = target_defaults[opt.dest]
        assert default is not REQUIRED
        if default is None and "default" in opt.help:
            continue
        assert f"(default: {opt.shown(default)})" in a.help, (verb, opt.flag, a.help)


def test_flag_values_reach_python_in_its_units():
    p = VERBS["track"]
    args = p.parse_args(["v.avi", "--out", "o", "--diameter-cm", "5", "--fps", "2000"])
    from granimpact.options import keywords

    kw = keywords(args)
    assert kw == {"out": "o", "diameter_m": pytest.approx(0.05), "fps": 2000.0}


@pytest.mark.parametrize("argv, hint", [
    (["simulate", "--v0", "1", "--out", "o", "--dur", "0.1"], "--duration"),
    (["track", "v.avi", "--out", "o", "--fsp", "2000"], "--fps"),
    (["report", "x.csv", "--out", "o", "--duration-s", "0.1"], "--duration"),
])
def test_no_abbreviations_and_a_hint(argv, hint, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"did you mean {hint}?" in err[0]
    assert err[0].startswith(f"granimpact {argv[0]}: error:")


def _flags(p):
    return [(a.option_strings, a.dest, a.default, a.required, a.nargs) for a in p._actions]


@pytest.mark.parametrize("verb", sorted(VERBS))
def test_a_verb_built_alone_is_the_verb_built_with_all(verb):
    # main() builds the arguments of the verb it runs only; they must be the same
    alone = cli.build_parser(only=(verb,))
    sub = next(a for a in alone._actions if isinstance(a, argparse._SubParsersAction))
    assert _flags(sub.choices[verb]) == _flags(VERBS[verb])
    assert sub.choices[verb].get_default("func") is VERBS[verb].get_default("func")
    others = [n for n in sub.choices if n != verb]
    assert all(len(sub.choices[n]._actions) == 1 for n in others)  # --help alone


def test_the_verbs_list_imports_none_of_the_packages_and_a_verb_only_its_own():
    import subprocess
    import sys

    probe = ("import sys; from granimpact import cli; rc = cli.main({argv!r}); "
             "print(sorted({{m.split('.')[0] for m in sys.modules}} & {{'tracking', "
             "'simulate', 'compare', 'numba', 'optuna', 'matplotlib', 'trackpy'}}))")

    def loaded(argv):
        done = subprocess.run([sys.executable, "-c", probe.format(argv=argv)],
                              capture_output=True, text=True, check=True)
        return done.stdout.strip().splitlines()[-1]

    assert loaded(["--help"]) == "[]"
    assert loaded(["plot", "--help"]) == "['compare', 'matplotlib']"
    assert "simulate" not in loaded(["track", "--help"])
