// Layout check of a report page, run inside headless Chromium by scripts/render_page.sh: for every
// figure, the SVG's own text bounding boxes must stay inside the figure, must not cross the edge
// of a plotting frame (a text is wholly inside a frame or wholly outside it), must not overlap
// one another, and the figure's axis labels (data-axes) must be drawn. Writes one line per
// figure (OK or FAIL ...) into a pre element with the id layout-report.
(function () {
  var TOL = 1.5;      // px of slack at a frame's edge
  var OVERLAP = 6;    // px^2 of overlap tolerated between two texts
  var out = [];
  function fmt(b) {
    return '[' + [b.x0, b.y0, b.x1, b.y1].map(function (v) { return v.toFixed(1); }).join(', ') + ']';
  }
  document.querySelectorAll('figure').forEach(function (f) {
    var id = f.id || '(figure)';
    var svg = f.querySelector('svg');
    if (!svg) { out.push('FAIL ' + id + ': no inline svg'); return; }
    var vb = svg.viewBox.baseVal;
    var r = svg.getBoundingClientRect();
    if (!(r.width > 0 && r.height > 0)) { out.push('FAIL ' + id + ': not rendered'); return; }
    var sx = vb.width / r.width, sy = vb.height / r.height;
    var frames = (f.getAttribute('data-frames') || '').split(';').filter(Boolean)
      .map(function (s) { return s.split(',').map(Number); });
    var boxes = [];
    svg.querySelectorAll('text').forEach(function (t) {
      var s = t.textContent.trim();
      if (!s) return;
      var b = t.getBoundingClientRect();
      boxes.push({ t: s, x0: (b.left - r.left) * sx, y0: (b.top - r.top) * sy,
                   x1: (b.right - r.left) * sx, y1: (b.bottom - r.top) * sy });
    });
    var fails = [];
    boxes.forEach(function (b) {
      if (b.x0 < -TOL || b.y0 < -TOL || b.x1 > vb.width + TOL || b.y1 > vb.height + TOL) {
        fails.push('text "' + b.t + '" leaves the figure ' + fmt(b));
      }
      frames.forEach(function (fr) {
        var meets = b.x0 < fr[2] - TOL && b.x1 > fr[0] + TOL && b.y0 < fr[3] - TOL && b.y1 > fr[1] + TOL;
        var inside = b.x0 >= fr[0] - TOL && b.x1 <= fr[2] + TOL && b.y0 >= fr[1] - TOL && b.y1 <= fr[3] + TOL;
        if (meets && !inside) {
          fails.push('text "' + b.t + '" ' + fmt(b) + ' crosses the frame [' + fr.join(', ') + ']');
        }
      });
    });
    for (var i = 0; i < boxes.length; i++) {
      for (var j = i + 1; j < boxes.length; j++) {
        var a = boxes[i], c = boxes[j];
        var w = Math.min(a.x1, c.x1) - Math.max(a.x0, c.x0);
        var h = Math.min(a.y1, c.y1) - Math.max(a.y0, c.y0);
        if (w > 0 && h > 0 && w * h > OVERLAP) {
          fails.push('texts "' + a.t + '" ' + fmt(a) + ' and "' + c.t + '" ' + fmt(c) + ' overlap');
        }
      }
    }
    (f.getAttribute('data-axes') || '').split('|').filter(Boolean).forEach(function (label) {
      if (!boxes.some(function (b) { return b.t === label; })) {
        fails.push('axis label "' + label + '" is not drawn');
      }
    });
    if (frames.length === 0) fails.push('no plotting frame');
    if (fails.length) {
      fails.forEach(function (m) { out.push('FAIL ' + id + ': ' + m); });
    } else {
      out.push('OK ' + id + ': ' + boxes.length + ' texts, ' + frames.length + ' frames');
    }
  });
  var pre = document.createElement('pre');
  pre.id = 'layout-report';
  pre.textContent = out.join('\n');
  document.body.appendChild(pre);
})();
