"""Renamed public names: the old spelling still works, warns with the new name, and cannot be mixed with it."""

import warnings

import pytest

from meshforge._deprecate import renamed_function, renamed_keyword
from meshforge.errors import ParameterError


@renamed_keyword("crease_angle", "feature_angle")
def _threshold(x, *, feature_angle=45.0):
    return x + feature_angle


def test_old_keyword_is_passed_on_as_the_new_one_with_a_warning():
    with pytest.warns(DeprecationWarning, match="'crease_angle' is deprecated.*use 'feature_angle'"):
        assert _threshold(1.0, crease_angle=2.0) == 3.0


def test_new_keyword_gives_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert _threshold(1.0, feature_angle=2.0) == 3.0


def test_old_and_new_keyword_together_are_a_parameter_error():
    with pytest.raises(ParameterError, match="feature_angle"):
        _threshold(1.0, crease_angle=2.0, feature_angle=3.0)


def test_renamed_function_warns_and_forwards():
    old = renamed_function(_threshold, "meshforge.old_threshold")
    with pytest.warns(DeprecationWarning, match="old_threshold is deprecated"):
        assert old(1.0, feature_angle=1.0) == 2.0
    assert old.__name__ == "old_threshold"
