"""Pure definitions and execution semantics: features, behaviours, HFAs, the library, the runtime."""

from hitab.model.behaviours import Behaviour, Context, Flag
from hitab.model.examples import Example, ExampleKind, ExampleStatus
from hitab.model.features import Feature, FeatureKind, FeatureUse
from hitab.model.hfa import HFA, Rules, State, TransitionFunction, register_transition_kind
from hitab.model.jsonfmt import library_from_json, library_to_json, load_library, save_library
from hitab.model.library import Library, basics, register_basics
from hitab.model.params import Param, Target
from hitab.model.render import to_dot, to_mermaid, to_text
from hitab.model.runtime import Event, FlagRaised, Runtime, StateChanged
from hitab.model.world import LineWorld, World, world_api_test

__all__ = [
    "HFA",
    "Behaviour",
    "Context",
    "Event",
    "Example",
    "ExampleKind",
    "ExampleStatus",
    "Feature",
    "FeatureKind",
    "FeatureUse",
    "Flag",
    "FlagRaised",
    "Library",
    "LineWorld",
    "Param",
    "Rules",
    "Runtime",
    "State",
    "StateChanged",
    "Target",
    "TransitionFunction",
    "World",
    "basics",
    "library_from_json",
    "library_to_json",
    "load_library",
    "register_basics",
    "register_transition_kind",
    "save_library",
    "to_dot",
    "to_mermaid",
    "to_text",
    "world_api_test",
]
