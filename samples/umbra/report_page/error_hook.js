// umbra report: every uncaught error or rejected promise of the page, shown
// in #errors (and counted in its data-count, which the tests read).
(function () {
  'use strict';
  function show(text) {
    var box = document.getElementById('errors');
    if (!box) return;
    box.hidden = false;
    box.dataset.count = String(Number(box.dataset.count || '0') + 1);
    box.appendChild(document.createTextNode('error: ' + text + '\n'));
  }
  window.addEventListener('error', function (e) {
    show((e.message || 'script error') + (e.filename ? ' (' + e.filename + ':' + e.lineno + ')' : ''));
  });
  window.addEventListener('unhandledrejection', function (e) { show('unhandled rejection: ' + e.reason); });
})();
