"""
Answer the robot's open question (calls /pbd/answer_question).

    pbd answer question-001 --mistake      a placement question: it was a mistake
    pbd answer question-001 --intended     ... it was meant (keep it as evidence)
    pbd answer question-002 --yes          a feature question: the feature matters
    pbd answer question-002 --no           ... it does not
    pbd answer question-003 --skip         either kind: no answer; the robot moves on

The learner asks on /pbd/question (``pbd echo /pbd/question --once``): about a placement
it suspects of being a mistake (strategy robust), or whether a feature matters
(``ask_features:=true``). The answer is used at once: the model is relearnt and
republished. Exit status: 0 accepted, 1 refused (not the open question, or not one of
its answers), 2 no learner answering.
"""
from __future__ import annotations

import sys

from pbd_msgs.srv import AnswerQuestion
from pbd_tools import graph
from pbd_tools.api import add_wait_arguments, call_once
from pbd_tools.message_data import message_to_yaml

ANSWERS = ("yes", "no", "mistake", "intended", "skip")


def add_arguments(parser) -> None:
    parser.add_argument("question_id", help="Question.question_id, e.g. question-001")
    answer = parser.add_mutually_exclusive_group(required=True)
    for name in ANSWERS:
        answer.add_argument(f"--{name}", dest="answer", action="store_const", const=name,
                            help={"yes": "the feature matters", "no": "the feature does not",
                                  "mistake": "the placement was a mistake: leave it out",
                                  "intended": "the placement was meant: keep it",
                                  "skip": "no answer"}[name])
    add_wait_arguments(parser)


def main(args) -> int:
    request = AnswerQuestion.Request(question_id=args.question_id, answer=args.answer)
    response = call_once("answer", AnswerQuestion, graph.ANSWER_QUESTION.path, request, args,
                         hint="is the learner node running?")
    if response is None:
        return 2
    sys.stdout.write(message_to_yaml(response))
    return 0 if response.accepted else 1
