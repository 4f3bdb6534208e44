% The Octave peers of bench/compare_peers.py: lsim (control package) on the closed-loop PD and a
% per-sample loop of the SMLC, on the workload smlc_bench --export-workload wrote. Writes, for
% each, NAME.txt (median wall seconds of a whole run) and NAME.bin (the error sequence,
% little-endian doubles) into outdir.
function compare_peers(workload_path, outdir)
  pkg load control
  w = jsondecode(fileread(workload_path));
  A = w.A; B = w.B(:); C = w.C(:).'; d = w.d(:);
  fs = w.sample_rate_hz; dt = 1 / fs; n = numel(d);

  % Closed-loop PD from d to e, state [x; e_prev] (as closed_loop_pd in compare_peers.py).
  K = w.pd.K; Lambda = w.pd.Lambda; m = size(A, 1);
  Acl = [A - K * (fs + Lambda) * (B * C), K * fs * B; C, 0];
  Bcl = [B; 0]; Ccl = [C, 0];
  sys = ss(Acl, Bcl, Ccl, 0, dt);
  times = zeros(1, 3);
  for r = 1:3
    t0 = cputime; y = lsim(sys, d); times(r) = cputime - t0;
  end
  write_result(outdir, 'lsim_pd', median(times), y);

  % Per-sample SMLC loop, the kernel's law with the z table the workload carries.
  g = w.smlc; ph = w.phase;
  P = ph.P; Q = ph.Q; act = ph.active; first = ph.first(:); Z = reshape(ph.z, act, P).';
  t0 = cputime;
  coeff = zeros(g.N, 1); x = zeros(m, 1); e_prev = 0; r = 0; kl_dt = g.KL * dt;
  e_out = zeros(n, 1);
  for i = 1:n
    e = C * x;
    idx = mod(first(r + 1) + (0:act - 1), g.N) + 1;
    zr = Z(r + 1, :);
    wff = zr * coeff(idx);
    s = (e - e_prev) * fs + g.Lambda * e;
    u = wff - g.K * s;
    coeff(idx) = coeff(idx) - kl_dt * zr.' * s;
    x = A * x + B * (u + d(i));
    e_prev = e;
    r = mod(r + Q, P);
    e_out(i) = e;
  end
  write_result(outdir, 'loop_smlc', cputime - t0, e_out);
end

function write_result(outdir, name, seconds, e)
  f = fopen(fullfile(outdir, [name '.txt']), 'w'); fprintf(f, '%.9g\n', seconds); fclose(f);
  f = fopen(fullfile(outdir, [name '.bin']), 'w', 'ieee-le'); fwrite(f, e(:), 'double'); fclose(f);
end
