"""The Gymnasium ids of `multilift_mj.gym` (registered on its import; imports nothing heavy)."""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

#: id → shipped scenario it flies.
ENV_IDS = {
    "multilift/Hover-v0": "hover_mc_cable_angle",
    "multilift/StepGust4-v0": "step_gust_4heli",
    "multilift/Transport4-v0": "transport_4heli",
    "multilift/Transport6-v0": "transport_6heli",
}
ENTRY_POINT = "multilift_mj.gym.core:MultiliftEnv"
#: `gymnasium.make_vec(id, K, vectorization_mode="vector_entry_point")`: K copies in one compiled call.
VECTOR_ENTRY_POINT = "multilift_mj.gym.vector:MultiliftVectorEnv"


def register_envs() -> None:
    """Register every id (once: a second call changes nothing). The environments end
    themselves at the scenario's duration, so no TimeLimit wrapper is registered."""
    for env_id, scenario in ENV_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT,
                     kwargs={"scenario": scenario}, nondeterministic=False)
