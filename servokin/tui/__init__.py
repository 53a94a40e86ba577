"""Full-screen terminal interfaces (Textual).

Only :mod:`servokin.tui.jog` imports Textual; the jog's logic (:mod:`.session`), its motion
thread (:mod:`.mover`) and its drawing (:mod:`.sketch`) do not, so they are tested and reused
without a terminal. Nothing in the core imports this package.
"""
