function [t, x, info] = ptc_closed_loop(scenario, q0, dq0, t_out, law, opts)
% PTC_CLOSED_LOOP  The nominal closed loop of a scenario's controller (no disturbance), integrated
% by ode45 (Dormand-Prince): M(q) q'' + C(q', q) q' + g(q) = u, with u = ptc_mex('torque', ...)
% and M, C q' + g = ptc_mex('mass' / 'nle', ...) from the scenario's plant.
%
%   [t, x, info] = ptc_closed_loop(scenario, q0, dq0, t_out [, law [, opts]])
%
% scenario: a TOML file name or text; q0, dq0: the initial state; t_out: increasing output times
% (at least two); law: 'ptc' (default) or 'itc'; opts: an odeset (default RelTol 1e-10, AbsTol
% 1e-12). Returns x = [q, dq] at t_out (one row per time) and info.switched / info.t_s (the
% controller's status at the end) and info.seconds (wall clock).
%
% The integration restarts at every given output time, so that a time at which the law changes
% (the switching time t0 + tau - epsilon, tau) is a step boundary: put them in t_out.
  if nargin < 5 || isempty(law), law = 'ptc'; end
  if nargin < 6 || isempty(opts), opts = odeset('RelTol', 1e-10, 'AbsTol', 1e-12); end
  h = ptc_mex('create', scenario, law);
  m = ptc_mex('model', scenario);
  cleanup = onCleanup(@() free_both(h, m));
  n = ptc_mex('dof', h);
  rhs = @(tt, xx) closed_loop_rhs(h, m, n, tt, xx);
  t = t_out(:);
  x = zeros(numel(t), 2 * n);
  x(1, :) = [q0(:); dq0(:)].';
  started = tic;
  for k = 1:numel(t) - 1
    [~, xs] = ode45(rhs, [t(k), t(k + 1)], x(k, :).', opts);
    x(k + 1, :) = xs(end, :);
  end
  info.seconds = toc(started);
  s = ptc_mex('status', h);
  info.switched = s.switched;
  info.t_s = s.t_s;
end

function dx = closed_loop_rhs(h, m, n, t, x)
  q = x(1:n);
  dq = x(n + 1:end);
  u = ptc_mex('torque', h, t, q, dq);
  dx = [dq; ptc_mex('mass', m, q) \ (u - ptc_mex('nle', m, q, dq))];
end

function free_both(h, m)
  ptc_mex('free', h);
  ptc_mex('free', m);
end
