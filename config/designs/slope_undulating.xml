<?xml version="1.0" encoding="UTF-8"?>
<!-- A 2 % slope rising to the east as a LandXML 1.2 TIN in a local site grid (docs/design.md):
     in I, z = 0.02 (x - 4) - 0.03 over x -10..40 m, y -6..6 m; the grid is E = x + 1000,
     N = y + 2000, Z = z + 100 (design.local_origin [1000, 2000, 100]). Points are N E Z.
     Used by config/scenarios/design_slope_undulating.yaml. -->
<LandXML version="1.2" xmlns="http://www.landxml.org/schema/LandXML-1.2">
  <Units><Metric linearUnit="meter" areaUnit="squareMeter" volumeUnit="cubicMeter"/></Units>
  <Surfaces>
    <Surface name="Slope 2 %">
      <Definition surfType="TIN">
        <Pnts>
          <P id="101">1994.000 990.000 99.6900</P>
          <P id="102">1994.000 1000.000 99.8900</P>
          <P id="103">1994.000 1010.000 100.0900</P>
          <P id="104">1994.000 1020.000 100.2900</P>
          <P id="105">1994.000 1030.000 100.4900</P>
          <P id="106">1994.000 1040.000 100.6900</P>
          <P id="107">2000.000 990.000 99.6900</P>
          <P id="108">2000.000 1000.000 99.8900</P>
          <P id="109">2000.000 1010.000 100.0900</P>
          <P id="110">2000.000 1020.000 100.2900</P>
          <P id="111">2000.000 1030.000 100.4900</P>
          <P id="112">2000.000 1040.000 100.6900</P>
          <P id="113">2006.000 990.000 99.6900</P>
          <P id="114">2006.000 1000.000 99.8900</P>
          <P id="115">2006.000 1010.000 100.0900</P>
          <P id="116">2006.000 1020.000 100.2900</P>
          <P id="117">2006.000 1030.000 100.4900</P>
          <P id="118">2006.000 1040.000 100.6900</P>
        </Pnts>
        <Faces>
          <F>101 102 108</F>
          <F>101 108 107</F>
          <F>102 103 109</F>
          <F>102 109 108</F>
          <F>103 104 110</F>
          <F>103 110 109</F>
          <F>104 105 111</F>
          <F>104 111 110</F>
          <F>105 106 112</F>
          <F>105 112 111</F>
          <F>107 108 114</F>
          <F>107 114 113</F>
          <F>108 109 115</F>
          <F>108 115 114</F>
          <F>109 110 116</F>
          <F>109 116 115</F>
          <F>110 111 117</F>
          <F>110 117 116</F>
          <F>111 112 118</F>
          <F>111 118 117</F>
        </Faces>
      </Definition>
    </Surface>
  </Surfaces>
</LandXML>
