"""The model's words: the names of the moves (Table 1) and of the ends of a trial, and the
codes the compiled loop stores them as.

Views, experiments and interfaces name a move or an outcome from here, without the
compiled loop's array layout (:mod:`bodyexp.model.loop.layout`, which takes these codes
from here too).
"""

#: Table 1's moves, by code: 0..4. In case A, speech action k = 5..9 asks the other
#: robot to make move k - 5.
MOVE_NAMES = ("keep", "slower", "faster", "left", "right")
N_MOVES = len(MOVE_NAMES)
KEEP, SLOWER, FASTER, LEFT, RIGHT = range(N_MOVES)

#: How a trial ends, by code; RUNNING while it goes on.
OUTCOMES = ("goal", "robot_collision", "wall_collision", "timeout")
GOAL, ROBOT_COLLISION, WALL_COLLISION, TIMEOUT = range(len(OUTCOMES))
RUNNING = -1
