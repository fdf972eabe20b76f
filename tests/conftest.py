"""The suite's two tiers: ``make test`` runs everything, ``make test-fast`` leaves out the tests marked
``slow``, those that start a simulator, a real SITL, a browser or a subprocess.

A test is marked ``slow`` when it or its module is in :data:`SLOW_TESTS` (it starts one of those
things itself or in a fixture of its module) or it uses one of :data:`SLOW_FIXTURES`; the ``sitl``
tests are ``slow`` too, and the few in :data:`HEAVY_TESTS` that start nothing but would take the
fast tier past a minute. The list is checked, not trusted: ``make test-fast`` sets
``SKYRELAY_TEST_FAST=1``, and then a test not marked ``slow`` that starts a subprocess, a
multiprocessing child or a simulator (:class:`sim.Swarm`) fails at once, naming what it started and
this file. So a new test that starts one either goes in the list or fails the fast tier; it is never
silently run there.
"""

from __future__ import annotations

import multiprocessing.process
import os
import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).parent

#: What starts a simulator, a SITL, a browser or a subprocess, in the test or in a fixture of its
#: module: a module (its path under ``tests/``: all its tests) or one test function
#: (``path::name``, all its parameters).
SLOW_TESTS = frozenset({
    "fleet/test_store.py::test_sigkill_mid_write_leaves_a_consistent_file",
    "fleet/test_timing_sim.py::test_a_delivery_flown_in_the_simulator_takes_the_predicted_time",
    "missions/test_mission_ardupilot.py::test_sim_a_booting_vehicle_is_waited_for",
    "missions/test_mission_ardupilot.py::test_sim_arming_in_auto_is_refused_and_fly_starts_in_guided",
    "missions/test_mission_ardupilot.py::test_sim_battery_failsafe_ends_the_follow_with_exit_code_4",
    "missions/test_mission_ardupilot.py::test_sim_verify_compares_what_arducopter_stores",
    "missions/test_mission_cli_autopilots.py",
    "missions/test_px4_mode_readiness.py",
    "missions/test_mission_client_sim.py",
    "missions/test_mission_flight.py::test_delivery_leg_grabs_the_parcel_at_pickup_and_drops_it_at_the_dropoff",
    "missions/test_mission_flight.py::test_mission_commands_build_upload_download_clear_and_fly",
    "missions/test_mission_flight.py::test_planned_helsinki_path_is_flown_to_the_end_without_collision_or_breach",
    "missions/test_mission_mavsdk.py",
    "missions/test_mission_reliability.py::test_mission_commands_talk_to_a_simulator_that_signs",
    "missions/test_mission_reliability.py::test_mission_fly_reports_a_fence_breach_of_the_simulator_and_exits_4",
    "missions/test_mission_storage.py::test_verify_passes_for_frame_3_items_px4_reads_back_in_frame_6_and_fails_on_a_real_difference",
    "service/test_api.py",
    "service/test_concurrent_reads.py",
    "service/test_api_fuzz.py",
    "service/test_intake.py",
    "service/test_live_page.py",
    "service/test_metrics.py",
    "service/test_remote_id_api.py",
    "service/test_serve_resume.py",
    "service/test_service_failure.py",
    "sim/test_cli.py::test_cli_runs_prints_events_and_serves_the_control_channel",
    "sim/test_cli.py::test_homes_file_places_each_vehicle",
    "sim/test_mavproxy.py",
    "sim/test_mavsdk.py",
    "sim/test_pytest_plugin.py",
    "sim/test_remote_id.py::test_ardupilot_refuses_to_arm_when_did_options_enforce_it",
    "sim/test_remote_id.py::test_mavsdk_sees_remote_id_through_mavlink_direct",
    "sim/test_remote_id.py::test_px4_refuses_to_arm_with_remote_id_failed",
    "sim/test_remote_id.py::test_pymavlink_counts_ardupilot_remote_id_and_its_relay",
    "sim/test_remote_id.py::test_pymavlink_counts_px4_remote_id_at_its_rates",
    "sim/test_remote_id.py::test_remote_id_frames_are_signed_on_every_link_of_a_signing_vehicle",
    "sim/test_shards.py::test_cli_refuses_too_many_networks_and_ends_the_run_when_one_child_fails",
    "sim/test_shards.py::test_fleet_telemetry_keeps_equal_sysids_of_two_networks_apart",
    "sim/test_shards.py::test_mavsdk_flies_a_vehicle_of_the_second_network",
    "sim/test_shards.py::test_two_networks_in_two_processes",
    "skyrelay/test_cli_startup.py::test_a_proof_of_no_path_imports_neither_numba_nor_scipy",
    "skyrelay/test_cli_startup.py::test_plan_on_a_cached_roadmap_imports_neither_scipy_sparse_nor_spatial",
    "skyrelay/test_cli_startup.py::test_plan_imports_the_planner_but_not_the_fleet_missions_or_simulator",
    "skyrelay/test_cli_startup.py::test_sim_help_imports_nothing_heavy",
    "skyrelay/test_cli_startup.py::test_the_command_list_imports_nothing_heavy",
    "skyrelay/test_cli_startup.py::test_version_imports_nothing_heavy",
    "skyrelay/test_cli_startup.py::test_world_validate_imports_the_world_model_only",
    "skyrelay/test_cli_world.py::test_no_traceback_from_the_installed_command",
    "skyrelay/test_dispatch_ardupilot.py",
    "skyrelay/test_dispatch_e2e.py",
    "skyrelay/test_dispatch_nofly.py",
    "skyrelay/test_dispatch_orders.py",
    "skyrelay/test_dispatch_remote_id.py",
    "skyrelay/test_dispatch_zones.py",
    "skyrelay/test_sim_child_cwd.py",
    "skyrelay/test_study.py::test_a_flown_point_reports_its_ground_holds_and_flown_makespan",
    "skyrelay/test_study.py::test_two_node_ray_cluster_gives_the_serial_table",
})

#: Tests that start nothing but are the slowest of the rest (each 13-29 s on a loaded machine, together
#: about a sixth of the fast tier's time on two workers), so that ``make test-fast`` stays under a
#: minute on two cores: they run in ``make test`` only.
HEAVY_TESTS = frozenset({
    "skyrelay/test_cli_fuzz_inputs.py::test_instance_files_with_timed_legs",
    "skyrelay/test_cli_fuzz_inputs.py::test_instance_files",
    "fleet/test_commands.py::test_pads_writes_a_homes_file_the_simulator_reads_with_the_dispatchers_pads",
    "fleet/test_commands.py::test_generate_then_schedule_writes_a_feasible_schedule_and_pictures",
    "fleet/dispatch/test_pads.py::test_each_drone_has_its_own_pad_and_no_parcel_waits_on_one",
    "fleet/dispatch/test_pads.py::test_one_drone_per_station_flies_from_the_first_spot_of_its_spiral",
})

#: Fixtures that start a simulator: a test using one (directly or through another fixture) is slow.
SLOW_FIXTURES = frozenset({"swarms", "mock_swarm", "mock_autopilot"})

FAST_ENV = "SKYRELAY_TEST_FAST"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        module = item.path.relative_to(TESTS).as_posix() if item.path.is_relative_to(TESTS) else ""
        function = f"{module}::{getattr(item, 'originalname', item.name)}"
        uses = set(getattr(item, "fixturenames", ()))
        listed = {module, function} & (SLOW_TESTS | HEAVY_TESTS)
        if listed or uses & SLOW_FIXTURES or item.get_closest_marker("sitl"):
            item.add_marker(pytest.mark.slow)


def _refuse(nodeid: str, what: str) -> None:
    pytest.fail(f"{nodeid} starts {what} but is not marked slow: add it or its module to SLOW_TESTS "
                f"in tests/conftest.py (make test-fast runs only tests that start none)", pytrace=False)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> object:
    """Under ``make test-fast``, a test outside the slow tier may not start a subprocess, a
    multiprocessing child or a simulator: not in the test, nor in any fixture set up for it (a
    module's or a session's too, as they are set up within the first test that wants them)."""
    if os.environ.get(FAST_ENV) != "1" or item.get_closest_marker("slow"):
        return (yield)
    with pytest.MonkeyPatch.context() as patch:
        _forbid_starts(patch, item.nodeid)
        return (yield)


def _forbid_starts(patch: pytest.MonkeyPatch, nodeid: str) -> None:
    def no_popen(self: subprocess.Popen, args: object, *rest: object, **kwargs: object) -> None:
        _refuse(nodeid, f"a subprocess ({args!r})")

    def no_process(self: multiprocessing.process.BaseProcess) -> None:
        _refuse(nodeid, f"a multiprocessing child ({self.name})")

    patch.setattr(subprocess.Popen, "__init__", no_popen)
    patch.setattr(multiprocessing.process.BaseProcess, "start", no_process)
    # the simulator's package is looked up, not imported: importing it here would load pymavlink before
    # tests/sim/conftest.py chooses MAVLink 2; a test that starts a swarm has imported it already
    swarm = getattr(sys.modules.get("sim"), "Swarm", None)
    if swarm is not None:
        def no_swarm(self: object, *args: object, **kwargs: object) -> None:
            _refuse(nodeid, "a simulator (sim.Swarm)")

        patch.setattr(swarm, "__init__", no_swarm)
