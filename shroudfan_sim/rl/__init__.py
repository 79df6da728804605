"""Reinforcement learning over the batch engine: Gymnasium environments of the hover hold in
ground effect and of the campaign's deck landing (docs/rl.md).  Importing the package
registers ``ShroudfanHover-v0`` and ``ShroudfanDeckLanding-v0`` with gymnasium.register
(``gymnasium.make("shroudfan_sim.rl:ShroudfanDeckLanding-v0")`` imports it first), each
with a single-vehicle entry point and a vector entry point (gymnasium.make_vec).  Pure model
code: no ROS here."""

import gymnasium

HOVER_ID = "ShroudfanHover-v0"
LANDING_ID = "ShroudfanDeckLanding-v0"

for _id, _name in ((HOVER_ID, "Hover"), (LANDING_ID, "DeckLanding")):
    if _id not in gymnasium.registry:
        gymnasium.register(
            id=_id,
            entry_point=f"shroudfan_sim.rl.envs:{_name}Env",
            vector_entry_point=f"shroudfan_sim.rl.envs:{_name}VectorEnv",
        )
