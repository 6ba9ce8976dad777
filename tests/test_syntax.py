"""The one lark error translator (`syntax`): what both readers' messages are built from."""

from __future__ import annotations

import lark
import pytest

from cpsdsl import syntax
from cpsdsl.pddl import read

pytestmark = pytest.mark.unit


def _error(text: str) -> lark.exceptions.UnexpectedInput:
    with pytest.raises(lark.exceptions.UnexpectedInput) as e:
        read.parser().parse(text)
    return e.value


def _language(*hints) -> syntax.Language:
    return syntax.Language({"NAME": "a name", "$END": "the end of the file"}, read._terminals, hints)


def test_a_refused_token_is_read_once_with_what_fits_there_in_the_languages_words():
    text = "(define (domain d) (:action))"
    s = syntax.slip(_error(text), text, _language())
    assert (s.at_end, s.word, s.offset, s.allowed, s.expected) == (False, ")", text.index("))"), {"NAME"}, "a name")


def test_the_end_of_the_text_is_a_slip_at_the_end():
    s = syntax.slip(_error("(define (domain d)"), "(define (domain d)", _language())
    assert s.at_end and s.word == "" and s.token is None


def test_the_first_hint_that_says_something_is_the_one_shown():
    text = "(define (domain d) (:action))"
    s = syntax.slip(_error(text), text, _language())
    hints = (lambda s, at: None, lambda s, at: f"met `{s.word}` {at}", lambda s, at: "never reached")
    assert _language(*hints).hint(s, "here") == "met `)` here"
    assert _language().hint(s) is None
