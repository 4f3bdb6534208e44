% Octave oracle for tests/oracle/test_oracle_octave.cpp (Octave with the control package).
% Reads a JSON request (state-space matrices, sample times, frequencies, loops), computes with
% the control package's own functions (ss, c2d zoh/tustin/prewarp/matched, freqresp, lsim,
% margin) and writes a JSON answer. Run as:
%   octave-cli --no-gui -q octave_oracle.m REQUEST.json ANSWER.json
1;

function m = mat_of(s)
  m = reshape(s.data(:), s.cols, s.rows).';
  if s.rows == 0 || s.cols == 0
    m = zeros(s.rows, s.cols);
  end
end

function v = flat_fr(H)
  % H: p x m x nf -> row vector in [nf][p][m] order
  [p, m, nf] = size(H);
  v = zeros(1, p * m * nf);
  idx = 1;
  for k = 1:nf
    for i = 1:p
      for j = 1:m
        v(idx) = H(i, j, k);
        idx = idx + 1;
      end
    end
  end
end

function v = flat_time(sys, n, kind)
  % responses on each input as [m][p][n] by lsim with a step or a unit pulse
  [p, m] = size(sys);
  v = zeros(1, m * p * n);
  idx = 1;
  t = (0:n-1).' * sys.tsam;
  for j = 1:m
    u = zeros(n, m);
    if strcmp(kind, "step")
      u(:, j) = 1;
    else
      u(1, j) = 1;
    end
    y = lsim(sys, u, t);
    for i = 1:p
      v(idx:idx+n-1) = y(:, i).';
      idx = idx + n;
    end
  end
end

function out = put_fr(out, key, H)
  v = flat_fr(H);
  out.([key "_re"]) = real(v);
  out.([key "_im"]) = imag(v);
end

function x = finite_or_flag(x)
  if isinf(x)
    x = "inf";
  elseif isnan(x)
    x = "nan";
  end
end

pkg load control
args = argv();
req = jsondecode(fileread(args{1}));
ans_ = struct();
ans_.octave_version = version();
ans_.control_version = pkg("describe", "control"){1}.version;
ans_.systems = struct();
systems = req.systems;
if ! iscell(systems)
  systems = num2cell(systems);
end
for q = 1:numel(systems)
  s = systems{q};
  A = mat_of(s.A); B = mat_of(s.B); C = mat_of(s.C); D = mat_of(s.D);
  o = struct();
  f = s.freqs_hz(:).';
  if s.dt == 0
    sys = ss(A, B, C, D);
    o = put_fr(o, "fr_c", freqresp(sys, 2 * pi * f));
    T = s.sample_time_s;
    fd = s.freqs_d_hz(:).';
    sysd = c2d(sys, T, "zoh");
    o = put_fr(o, "fr_zoh", freqresp(sysd, 2 * pi * fd));
    o.step_zoh = flat_time(sysd, s.nsteps, "step");
    o.pulse_zoh = flat_time(sysd, s.nsteps, "pulse");
    o = put_fr(o, "fr_tustin", freqresp(c2d(sys, T, "tustin"), 2 * pi * fd));
    if s.prewarp_hz > 0
      o = put_fr(o, "fr_prewarp", freqresp(c2d(sys, T, "prewarp", 2 * pi * s.prewarp_hz), 2 * pi * fd));
    end
    if s.matched
      o = put_fr(o, "fr_matched", freqresp(c2d(sys, T, "matched"), 2 * pi * fd));
    end
  else
    sys = ss(A, B, C, D, s.dt);
    o = put_fr(o, "fr_d", freqresp(sys, 2 * pi * f));
    o.step_d = flat_time(sys, s.nsteps, "step");
    o.pulse_d = flat_time(sys, s.nsteps, "pulse");
  end
  ans_.systems.(s.key) = o;
end
ans_.margins = {};
if isfield(req, "margins")
  loops = req.margins;
  if ! iscell(loops)
    loops = num2cell(loops);
  end
  for q = 1:numel(loops)
    l = loops{q};
    sys = ss(mat_of(l.A), mat_of(l.B), mat_of(l.C), mat_of(l.D), l.dt);
    [gm, pm, wg, wp] = margin(sys, l.tol);
    r = struct("name", l.name, "gm", finite_or_flag(gm), "pm_deg", finite_or_flag(pm), ...
               "gm_freq_hz", finite_or_flag(wg / (2 * pi)), "pm_freq_hz", finite_or_flag(wp / (2 * pi)));
    ans_.margins{end + 1} = r;
  end
end
fid = fopen(args{2}, "w");
fputs(fid, jsonencode(ans_));
fclose(fid);
