"""Action feedback topics (``<Action>_FeedbackMessage``) are recorded with a full schema."""

from __future__ import annotations

import pytest

from hilare.recording.recorder import message_class
from hilare.recording.schema import SchemaError, message_definition, split_type


def test_the_feedback_message_definition_is_built_from_the_action_file() -> None:
    text = message_definition("hilare_msgs/action/LocoTrack_FeedbackMessage")
    first, *deps = text.split("=" * 80)
    assert first.splitlines() == ["unique_identifier_msgs/UUID goal_id",
                                  "hilare_msgs/LocoTrack_Feedback feedback", ""]
    names = [d.split("\n")[1] for d in deps]
    assert names[:2] == ["MSG: unique_identifier_msgs/UUID", "MSG: hilare_msgs/LocoTrack_Feedback"]
    feedback = deps[1]
    # the third part of LocoTrack.action, and nothing of its goal or result
    assert "float64 position_error" in feedback and "string poster" not in feedback
    assert "MSG: hilare_msgs/Activity" in text  # the feedback's own dependencies follow


def test_the_feedback_message_class_is_the_generated_one() -> None:
    cls = message_class("hilare_msgs/action/LocoTrack_FeedbackMessage")
    msg = cls()
    assert hasattr(msg, "goal_id") and hasattr(msg.feedback, "position_error")


@pytest.mark.parametrize("name", ["hilare_msgs/action/LocoTrack", "hilare_msgs/srv/Abort",
                                  "nonsense"])
def test_other_names_are_not_message_types(name: str) -> None:
    with pytest.raises(SchemaError):
        split_type(name)
