function test_ptc_mex(scenario, t_ref, q_ref, tol)
% TEST_PTC_MEX  Checks ptc_mex from GNU Octave or MATLAB: handles, status, reset, errors, and the
% paper's closed loop (Section IV-B, Fig. 2) integrated by ode45 against a reference.
%
%   test_ptc_mex(scenario, t_ref, q_ref, tol)
%
% scenario: scenarios/paper-fig2.toml; t_ref: output times (s), increasing from the scenario's t0;
% q_ref: the library's q at those times (one row per time); tol: the largest |q - q_ref| allowed
% (rad). Prints the torques along fixed states (for the caller to compare with the library), the
% closed loop's q and its difference from q_ref, and 'ok'; raises an error on any failure.
  failures = {};

  % controller: torques at the states of tests/c/states.h
  h = ptc_mex('create', scenario);
  check(isa(h, 'uint64') && isscalar(h), 'create returns a uint64 scalar');
  check(ptc_mex('dof', h) == 2, 'dof');
  for k = 0:49
    [t, q, dq] = state(k);
    u = ptc_mex('torque', h, t, q, dq);
    check(isequal(size(u), [2, 1]), 'torque is a 2 x 1 column');
    printf_('torque %d %.17g %.17g\n', k, u(1), u(2));
  end
  s = ptc_mex('status', h);
  check(s.switched && s.t_s == 19, 'switched at t_s = 19 s after the states past it');
  check(s.kappa_dot > 1 && isfinite(s.ratio), 'status: kappa_dot, ratio');
  ptc_mex('reset', h, 100);
  [~, q, dq] = state(0);
  u100 = ptc_mex('torque', h, 100, q, dq);
  s = ptc_mex('status', h);
  check(~s.switched && isnan(s.t_s) && s.kappa_dot == 1, 'reset clears the switch');
  printf_('reset %.17g %.17g\n', u100(1), u100(2));
  % row vectors are accepted as well
  check(isequal(ptc_mex('torque', h, 100, q.', dq.'), u100), 'row vectors');

  % the ITC of the scenario, and the scenario given as text
  text = fileread(scenario);
  hi = ptc_mex('create', text, 'itc');
  s = ptc_mex('status', hi);
  check(s.kappa_dot == 1 && s.ratio == 0 && ~s.switched, 'the ITC has kappa_dot = 1');
  ptc_mex('free', hi);

  % the model
  m = ptc_mex('model', scenario);
  [~, q, dq] = state(3);
  M = ptc_mex('mass', m, q);
  check(isequal(size(M), [2, 2]) && isequal(M, M.') && all(eig(M) > 0), 'M(q) symmetric > 0');
  b = ptc_mex('nle', m, q, dq);
  printf_('model %.17g %.17g %.17g %.17g %.17g %.17g\n', M(1, 1), M(1, 2), M(2, 1), M(2, 2), ...
          b(1), b(2));

  % the Panda from the shipped URDF, fingers held
  pm = ptc_mex('urdf', 'builtin:panda', {'panda_finger_joint1', 'panda_finger_joint2'}, [0.02, 0.02]);
  check(ptc_mex('dof', pm) == 7, 'the Panda has 7 joints with the fingers held');
  Mp = ptc_mex('mass', pm, [-0.9, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785]);
  printf_('panda-mass');
  printf_(' %.17g', Mp.');
  printf_('\n');
  ptc_mex('free', pm);
  expect_error(@() ptc_mex('urdf', 'builtin:panda'), 'ptc:library', 'mimics');
  expect_error(@() ptc_mex('urdf', 'builtin:nao'), 'ptc:badInput', 'no built-in URDF');
  expect_error(@() ptc_mex('urdf', 'builtin:panda', {'panda_finger_joint1'}, [0.02, 0.02]), 'ptc:badInput', 'lock_values must be a real double vector of 1');

  % errors: identifier and message
  expect_error(@() ptc_mex('torque', h, 1, [0; 0; 0], [0; 0]), 'ptc:badInput', 'q must be a real double vector of 2');
  expect_error(@() ptc_mex('torque', h, 1, [NaN; 0], [0; 0]), 'ptc:badInput', 'finite');
  expect_error(@() ptc_mex('torque', h, [1, 2], [0; 0], [0; 0]), 'ptc:badInput', 't must be a real double scalar');
  expect_error(@() ptc_mex('torque', h, 1, [0; 0]), 'ptc:badInput', 'usage');
  expect_error(@() ptc_mex('torque', m, 1, [0; 0], [0; 0]), 'ptc:badHandle', 'is a model, not a controller');
  expect_error(@() ptc_mex('mass', h, [0; 0]), 'ptc:badHandle', 'is a controller, not a model');
  expect_error(@() ptc_mex('torque', double(h), 1, [0; 0], [0; 0]), 'ptc:badHandle', 'uint64 scalar');
  expect_error(@() ptc_mex('torque', h + 12345, 1, [0; 0], [0; 0]), 'ptc:badHandle', 'no live controller');
  expect_error(@() ptc_mex('reset', h, Inf), 'ptc:badInput', 't0 must be finite');
  expect_error(@() ptc_mex('create', scenario, 'pid'), 'ptc:badInput', '''ptc'' or ''itc''');
  expect_error(@() ptc_mex('create', 'no/such/file.toml'), 'ptc:badInput', 'cannot open');
  expect_error(@() ptc_mex('create', strrep(text, 'epsilon = 1.0', 'epsilon = 9e9')), 'ptc:library', 'ptc.switching.epsilon');
  expect_error(@() ptc_mex('create', sprintf('name = "x"\n')), 'ptc:library', 'missing field');
  expect_error(@() ptc_mex('urdf', sprintf('<robot name="r">\n</robot>')), 'ptc:library', 'no links');
  expect_error(@() ptc_mex('fly'), 'ptc:badInput', 'unknown command');
  expect_error(@() ptc_mex(), 'ptc:badInput', 'first argument must be a command');
  ptc_mex('free', h);
  expect_error(@() ptc_mex('torque', h, 1, [0; 0], [0; 0]), 'ptc:badHandle', 'no live controller');
  expect_error(@() ptc_mex('free', h), 'ptc:badHandle', 'no live');
  ptc_mex('free', m);
  check(ptc_mex('count') == 0, 'every handle freed');
  % clearing the MEX file frees every live handle (mexAtExit); old handles stay invalid
  h = ptc_mex('create', scenario);
  check(ptc_mex('count') == 1, 'one live handle');
  clear('ptc_mex');
  check(ptc_mex('count') == 0, 'clear ptc_mex frees the handles');
  expect_error(@() ptc_mex('status', h), 'ptc:badHandle', 'no live controller');

  % the closed loop by ode45, against the reference
  [~, q0, dq0] = state(-1);
  [t, x, info] = ptc_closed_loop(scenario, q0, dq0, t_ref);
  check(info.switched && info.t_s == 19, 'the closed loop switched at 19 s');
  check(ptc_mex('count') == 0, 'the closed loop freed its handles');
  worst = 0;
  for k = 1:numel(t)
    dk = max(abs(x(k, 1:2) - q_ref(k, :)));
    worst = max(worst, dk);
    printf_('closed-loop %.17g %.17g %.17g %.3g\n', t(k), x(k, 1), x(k, 2), dk);
  end
  printf_('closed-loop-max-difference %.3g rad (tolerance %.3g), %.2f s\n', worst, tol, info.seconds);
  check(worst <= tol, sprintf('closed loop within %g rad of the reference (%g)', tol, worst));

  if ~isempty(failures)
    error('ptc:test', 'test_ptc_mex: %d failed:\n  %s', numel(failures), strjoin(failures, '\n  '));
  end
  printf_('ok\n');

  function check(cond, what)
    if ~cond
      failures{end + 1} = what;
    end
  end

  function expect_error(f, id, text)
    try
      f();
      failures{end + 1} = sprintf('no error (%s)', id);
    catch e
      if ~strcmp(e.identifier, id) || isempty(strfind(e.message, text))
        failures{end + 1} = sprintf('wanted %s "%s", got %s "%s"', id, text, e.identifier, e.message);
      end
    end
  end
end

function [t, q, dq] = state(k)
% As ptc_test_state in tests/c/states.h; k = -1 gives the scenario's initial state.
  if k < 0
    t = 0; q = [0; 0]; dq = [0; 0];
    return;
  end
  t = 0.41 * k;
  q = [0.03 * k - 0.2; 0.001 * mod(k, 7) - 0.003];
  dq = [0.05 - 0.002 * k; 0.0005 * mod(k, 5)];
end

function printf_(varargin)
  fprintf(1, varargin{:});
end
