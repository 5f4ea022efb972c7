"""The model contract (``validate.contract``) on every registered model, the protocols'
agreement with ``check_model``, and the contract's own verdicts on made-up models."""

from pathlib import Path

import pytest

from skyref.validate.registry import get_model, model_names
from skyref.atmosphere.models.base import METHODS, PROTOCOLS, CaseLike, Model
from skyref.validate.contract import check_contract, contract_failures
from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import Case


@pytest.mark.parametrize("name", model_names())
def test_every_registered_model_keeps_the_contract(name):
    assert not contract_failures(get_model(name))


@pytest.mark.parametrize("name", model_names())
def test_a_model_is_an_instance_of_its_capabilities_protocols(name):
    model = get_model(name)
    assert isinstance(model, Model)
    assert all(isinstance(model, PROTOCOLS[capability]) for capability in model.capabilities)


def test_the_protocols_declare_check_models_methods_and_a_case_is_caselike():
    assert all(callable(getattr(PROTOCOLS[capability], method)) for capability, method in METHODS.items())
    assert isinstance(Case(load_atmosphere("earth-bruneton"), 0.5), CaseLike)


#: Made-up models named by path, as a user's (``stub_models.py``).
STUBS = Path(__file__).with_name("stub_models.py")


@pytest.mark.parametrize("stub, failed", [("GOOD", []), ("ZEROS", ["sky_radiance mars"]),
                                          ("NO_NAN", ["sky_radiance rgb NaN", "sky_radiance spectral NaN"])])
def test_the_contract_names_the_rule_a_model_breaks(stub, failed):
    model = get_model(f"{STUBS}:{stub}")
    assert [check.name for check in check_contract(model) if not check.passed] == failed
