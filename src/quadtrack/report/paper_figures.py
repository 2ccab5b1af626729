"""The captions of the figures of ``quadtrack reproduce``, by figure stem."""

from __future__ import annotations

FIGURE_CAPTIONS = {
    "fig2_coupled": "Scenario I in the coupled model, default gains: the six signals of each "
    "controller against their references (dashed black; dotted: the roll and pitch the "
    "position loop commands). Bars under each panel: when a rotor was at a speed limit or "
    "the tilt was clamped.",
    "fig2_literal": "Scenario I in the paper-literal reading of eq. (6), default gains; as "
    "fig2_coupled.",
    "fig2_coupled_tuned": "Scenario I in the coupled model with the tuned gains.",
    "inputs_I_coupled": "The four inputs of Scenario I (coupled model): solid, what the "
    "rotors applied (the mixer of the recorded rotor speeds); dashed, the law's command "
    "where the rotors did not deliver it (a negative thrust command, for instance, is "
    "applied as 0). An axis cut short of a spike says so above the panel.",
    "inputs_I_literal": "The inputs of Scenario I in the paper-literal reading; as "
    "inputs_I_coupled.",
    "fig3_positions": "Scenario II: z, x and y of SMC-BS and backstepping against the "
    "stepping reference.",
    "fig4_angles": "Scenario II: roll, pitch and yaw; roll and pitch are set by each "
    "position loop (dotted: what it commanded).",
    "fig5_altitude": "Scenario III: the altitude step of SMC-BS and PID.",
    "fig6_angles": "Scenario IV, SMC-BS: the angles without (solid) and with noise and "
    "disturbance (darker, thinner); below, their difference against the settling band "
    "(green) from the end of the undisturbed transient (dashed line). A difference outside "
    "the band is visible in the settling metrics.",
    "fig7_altitude": "Scenario IV, SMC-BS: the altitude without and with the sin(2t) "
    "disturbance; below, the difference, as fig6_angles.",
    "sliding_IV": "Scenario IV, SMC-BS: the sliding variables s = ė + α e of roll, pitch, "
    "yaw [rad/s] and z [m/s], without and with noise and disturbance.",
    "inputs_IV": "Scenario IV, SMC-BS: the inputs without and with noise and disturbance "
    "(applied solid, command dashed where it differs); the bars mark rotor saturation.",
}
