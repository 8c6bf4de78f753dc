//! Design tools: Lyapunov equation, eq. A-7, Assumption 1, output assessment, torque bounds, Algorithm 1.
