

def test_a_reset_simulation_runs_its_faults_again_bit_for_bit():
    """`Simulation.reset` keeps the MuJoCo model: the faults of the first run are undone
    (tendon stiffness, hook mask, allocator, angle, trim) and happen again."""
    sc = load_scenario("hover_mc_cable_angle", {**BREAK_1, "faults.1.t_s": 0.3, "sim.duration_s": 0.8})
    sim = Simulation(sc, loop="python")
    first = sim.run()
    second = sim.reset().run()
    fresh = Simulation(sc, loop="python").run()
    for key, x in fresh.timeseries.items():
        np.testing.assert_array_equal(second.timeseries[key], x, err_msg=key)
        np.testing.assert_array_equal(first.timeseries[key], x, err_msg=key)
