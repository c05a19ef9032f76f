"""The wire protocol of paper 4.2 / DESIGN.md: a sans-IO codec for both ends, the master link
over pyserial, and the robot-side link used by the emulator."""
