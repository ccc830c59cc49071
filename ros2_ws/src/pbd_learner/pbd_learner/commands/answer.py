"""Answer the robot's question "does this feature matter?" (calls /pbd/answer_feature_question).

The learner asks on /pbd/feature_question (``pbd echo /pbd/feature_question --once``) when
it runs with ``ask_features:=true`` and several feature subsets still fit every
demonstration. The answer is used at once: the model is relearnt and republished.
Exit status: 0 accepted, 1 refused (no such open question), 2 no learner answering.
"""
from __future__ import annotations

import sys

from pbd_msgs.srv import AnswerFeatureQuestion
from pbd_tools import graph
from pbd_tools.api import add_wait_arguments, call_once
from pbd_tools.message_data import message_to_yaml


def add_arguments(parser) -> None:
    parser.add_argument("question_id", help="FeatureQuestion.question_id, e.g. question-001")
    answer = parser.add_mutually_exclusive_group(required=True)
    answer.add_argument("--yes", dest="matters", action="store_true", help="the feature matters")
    answer.add_argument("--no", dest="matters", action="store_false",
                        help="the feature does not matter")
    add_wait_arguments(parser)


def main(args) -> int:
    request = AnswerFeatureQuestion.Request(question_id=args.question_id, matters=args.matters)
    response = call_once("answer", AnswerFeatureQuestion, graph.ANSWER_FEATURE_QUESTION.path,
                         request, args, hint="is the learner node running?")
    if response is None:
        return 2
    sys.stdout.write(message_to_yaml(response))
    return 0 if response.accepted else 1
