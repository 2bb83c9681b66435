"""The threaded chunk drivers: each runs a serial kernel on chunks of the batch, one per thread.

``*_chunks(..., n_chunks)`` slices every per-world argument into ``n_chunks`` contiguous
chunks and calls the serial kernel on each in a ``prange`` (numba's threads): every world is
computed alone, so the result is the serial one bit for bit (``tests/test_threads.py``). No law
here. ``core/threads.py`` decides when to use them (``set_num_threads``, chunk sizes).
"""

from __future__ import annotations

from numba import njit, prange

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)
from .events import update_events
from .guidance_params import ACTION_SCRIPTED
from .guidance_rows import guidance_obs_rows
from .observe import observe
from .physics import step_physics
from .prey import prey_heading_batch


# -- the threaded wrappers: the serial kernel on each chunk of the batch ---------------------------
@njit(cache=True, parallel=True)
def step_physics_chunks(rp, rh, rs, pp, ph, ps, op, orad, act, prey_h_cmd, prey_s_cmd, dt,
                        v_max, vp_max, k1, k2, substeps, turn_max, d, prey_r, arena, has_arena,
                        out_rpath, out_ppath, out_rlen, out_plen, out_rtouch, out_ptouch,
                        n_chunks):
    nb = rp.shape[0]
    for c in prange(n_chunks):
        lo, hi = nb * c // n_chunks, nb * (c + 1) // n_chunks
        step_physics(rp[lo:hi], rh[lo:hi], rs[lo:hi], pp[lo:hi], ph[lo:hi], ps[lo:hi],
                     op[lo:hi], orad[lo:hi], act[lo:hi], prey_h_cmd[lo:hi], prey_s_cmd[lo:hi],
                     dt, v_max, vp_max, k1, k2, substeps, turn_max, d, prey_r, arena, has_arena,
                     out_rpath[lo:hi], out_ppath[lo:hi], out_rlen[lo:hi], out_plen[lo:hi],
                     out_rtouch[lo:hi], out_ptouch[lo:hi])


@njit(cache=True, parallel=True)
def update_events_chunks(rpath, ppath, rp, pp, op, orad, in_form, time, rlen, plen, dt, l0,
                         exit_factor, d, prey_r, band_r, gap_lim, eps_r, eps_g, hold, hold_cap,
                         lam, n_heads, arena, has_arena, min_sep,
                         min_clear, robot_coll, obst_coll, path, prey_path, t_l0,
                         contained_now, contained_since, longest_contained, t_enclose,
                         founders, formed_now, formed_since, t_formation, form_radius_err,
                         form_gap_err,
                         t_contact, t_rcoll, t_ocoll, robot_contact, obst_contact,
                         range_before, w_robot, w_prey, out_range, out_ronset, out_oonset,
                         out_enclosed, out_contact_time, out_first, out_rterms, out_pterms,
                         out_rreward, out_preward, n_chunks):
    nb = rp.shape[0]
    for c in prange(n_chunks):
        lo, hi = nb * c // n_chunks, nb * (c + 1) // n_chunks
        update_events(rpath[lo:hi], ppath[lo:hi], rp[lo:hi], pp[lo:hi], op[lo:hi], orad[lo:hi],
                      in_form[lo:hi], time[lo:hi], rlen[lo:hi], plen[lo:hi], dt, l0,
                      exit_factor, d, prey_r, band_r, gap_lim, eps_r, eps_g, hold, hold_cap,
                      lam, n_heads, arena, has_arena, min_sep[lo:hi], min_clear[lo:hi],
                      robot_coll[lo:hi], obst_coll[lo:hi],
                      path[lo:hi], prey_path[lo:hi], t_l0[lo:hi], contained_now[lo:hi],
                      contained_since[lo:hi], longest_contained[lo:hi], t_enclose[lo:hi],
                      founders[lo:hi], formed_now[lo:hi], formed_since[lo:hi], t_formation[lo:hi],
                      form_radius_err[lo:hi], form_gap_err[lo:hi], t_contact[lo:hi],
                      t_rcoll[lo:hi], t_ocoll[lo:hi], robot_contact[lo:hi],
                      obst_contact[lo:hi], range_before[lo:hi], w_robot, w_prey,
                      out_range[lo:hi], out_ronset[lo:hi], out_oonset[lo:hi],
                      out_enclosed[lo:hi], out_contact_time[lo:hi], out_first[lo:hi],
                      out_rterms[lo:hi], out_pterms[lo:hi], out_rreward[lo:hi],
                      out_preward[lo:hi])


@njit(cache=True, parallel=True)
def observe_chunks(rp, rh, rs, pp, ph, ps, op, orad, in_form, L, V, vp_max, k_obs, arena,
                   has_arena, obs_walls, robot_out, prey_out, n_chunks):
    nb = rp.shape[0]
    for c in prange(n_chunks):
        lo, hi = nb * c // n_chunks, nb * (c + 1) // n_chunks
        observe(rp[lo:hi], rh[lo:hi], rs[lo:hi], pp[lo:hi], ph[lo:hi], ps[lo:hi], op[lo:hi],
                orad[lo:hi], in_form[lo:hi], L, V, vp_max, k_obs, arena, has_arena, obs_walls,
                robot_out[lo:hi], prey_out[lo:hi])


@njit(cache=True, parallel=True)
def guidance_obs_rows_chunks(obs, layout, k_obs, n_others, length_scale, m_oside, m_aside,
                             m_partner, m_aspect, m_rate, m_seen, alpha, prm, tracking,
                             avoidance, offsets, grid, learner, action_mode, walls, out_act,
                             out_act64, out_mode, out_oside, out_aside, out_partner,
                             out_aspect, out_rate, out_seen, n_chunks):
    nr = obs.shape[0]
    for c in prange(n_chunks):
        lo, hi = nr * c // n_chunks, nr * (c + 1) // n_chunks
        res = learner[lo:hi] if action_mode != ACTION_SCRIPTED else learner[0:1]
        guidance_obs_rows(obs[lo:hi], layout, k_obs, n_others, length_scale, m_oside[lo:hi],
                          m_aside[lo:hi], m_partner[lo:hi], m_aspect[lo:hi], m_rate[lo:hi],
                          m_seen[lo:hi], alpha[lo:hi], prm, tracking, avoidance, offsets, grid,
                          res, action_mode, walls[lo:hi], out_act[lo:hi], out_act64[lo:hi],
                          out_mode[lo:hi], out_oside[lo:hi], out_aside[lo:hi],
                          out_partner[lo:hi], out_aspect[lo:hi], out_rate[lo:hi],
                          out_seen[lo:hi])


@njit(cache=True, parallel=True)
def prey_heading_batch_chunks(pp, ph, ps, th0, time, pr, rh, rs, in_form, op, orad, prm, model,
                              arena, has_arena, n_cand, raw, out, n_chunks):
    nb = pp.shape[0]
    for c in prange(n_chunks):
        lo, hi = nb * c // n_chunks, nb * (c + 1) // n_chunks
        prey_heading_batch(pp[lo:hi], ph[lo:hi], ps[lo:hi], th0[lo:hi], time[lo:hi], pr[lo:hi],
                           rh[lo:hi], rs[lo:hi], in_form[lo:hi], op[lo:hi], orad[lo:hi], prm,
                           model, arena, has_arena, n_cand, raw, out[lo:hi])
